#pragma once
// Private to src/modes: the shift-inverted operator of the block solver
// (block_lanczos.cpp) on blocks of right-hand sides, by CHOLMOD or by the
// dense block-tridiagonal factorisation by layer.
#include <memory>
#include <string>

#include "grainwave/modes/eigensolver.hpp"

namespace grainwave::modes_internal {

/// Y = (A - sigma I)^-1 X for blocks of p right-hand sides (column-major,
/// n rows, leading dimensions ldx, ldy; X and Y do not overlap).
struct BlockInverse {
  virtual ~BlockInverse() = default;
  virtual void solve(const double* X, int ldx, int p, double* Y, int ldy) = 0;
};

/// The factor request r.factor asks for, of A - sigma I with A = S K S, S =
/// diag(sc) = M^-1/2: layers when the couplings allow it (automatic) or
/// were asked for (layers; std::invalid_argument when dof_block couples
/// layers further apart), CHOLMOD otherwise.  `solver` is set to
/// "block/layers" or "block/cholmod".
std::unique_ptr<BlockInverse> make_shift_inverse(const SparseMatrix& K, const Eigen::VectorXd& m,
                                                 const Eigen::VectorXd& sc, const ModeRequest& r, double sigma,
                                                 std::string& solver);

/// Sylvester inertia of A - sigma I: the number of eigenvalues of A = S K S
/// below sigma, i.e. the negative eigenvalues of the congruent block
/// diagonal factor D of A - sigma I = L D L^T, from the factor route
/// make_shift_inverse would take for r (layers: the Schur complements S_t,
/// each counted by a Bunch-Kaufman LDL^T, LAPACK dsytrf; CHOLMOD: the
/// negative pivots of its simplicial LDL^T).  Throws std::runtime_error when
/// a pivot block is exactly singular (sigma is an eigenvalue).
long count_below_shift(const SparseMatrix& K, const Eigen::VectorXd& m, const Eigen::VectorXd& sc,
                       const ModeRequest& r, double sigma);

}  // namespace grainwave::modes_internal
