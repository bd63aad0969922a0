#pragma once
// The CHOLMOD shift-invert operator of the window solvers
// (src/modes/shift_invert.cpp): y = (A - sigma I)^(-1) x with
// A = M^(-1/2) K M^(-1/2) (docs/theory.md section 7).
#include <Eigen/Core>

#include "grainwave/contact/stiffness.hpp"

namespace grainwave {

/// Fill-reducing ordering for the CHOLMOD factorisation.
enum class Ordering { natural, amd, metis, best };

/// The fill of a sparse direct factor of a symmetric matrix with K's
/// pattern (K - sigma M has it for every sigma): the entries of its
/// simplicial L (diagonal included) and the flops of its factorisation, from
/// CHOLMOD's symbolic analysis alone (no numerical factorisation), in the
/// given ordering.  What `grainwave check` sizes factors by is checked
/// against it (tests/run/test_limits.cpp) and bench/factor_fill.cpp reports
/// it for wide columns.
struct FactorFill {
  double entries = 0.0;
  double flops = 0.0;
};
FactorFill symbolic_fill(const SparseMatrix& K, Ordering ordering);

/// Shift-invert operator in the concept Spectra expects (rows, cols,
/// set_shift, perform_op): y = (A - sigma I)^(-1) x with A = M^(-1/2) K
/// M^(-1/2), through a CHOLMOD simplicial LDL^T factorisation.  perform_op
/// does one right-hand side; solve_block does several in one pass.
class CholmodShiftInvert {
 public:
  using Scalar = double;
  /// K, m as for solve_modes (modes/eigensolver.hpp); the matrices are copied.
  CholmodShiftInvert(const SparseMatrix& K, const Eigen::VectorXd& m, Ordering ordering = Ordering::amd);
  ~CholmodShiftInvert();
  CholmodShiftInvert(const CholmodShiftInvert&) = delete;
  CholmodShiftInvert& operator=(const CholmodShiftInvert&) = delete;
  Eigen::Index rows() const { return n_; }
  Eigen::Index cols() const { return n_; }
  /// Factorise A - sigma I [sigma in rad^2/s^2].  Throws std::runtime_error
  /// when CHOLMOD fails (e.g. sigma is an eigenvalue to machine precision).
  void set_shift(double sigma);
  /// y = (A - sigma I)^(-1) x, x and y of length rows().
  void perform_op(const double* x, double* y) const;
  /// Y = (A - sigma I)^(-1) X, shape (n, k), in one CHOLMOD call.
  void solve_block(const Eigen::MatrixXd& X, Eigen::MatrixXd& Y) const;
  long solves() const { return solves_; }
  /// Negative entries of D in the LDL^T of the last set_shift: by
  /// Sylvester's law of inertia the number of eigenvalues of A below sigma.
  long negative_pivots() const;

 private:
  struct Impl;
  Impl* impl_;
  Eigen::Index n_;
  mutable long solves_ = 0;
};

}  // namespace grainwave
