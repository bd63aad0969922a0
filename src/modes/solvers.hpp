#pragma once
// Private to src/modes: what the solvers of solve_modes (eigensolver.cpp)
// share, and the window solvers' entry points (shift_invert.cpp,
// block_lanczos.cpp).
#include <numbers>
#include <string>

#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/util/progress.hpp"

namespace grainwave::modes_internal {

/// Scaled standard form A = S K S, S = diag(s) = M^-1/2 (sparse, both triangles).
inline SparseMatrix scaled(const SparseMatrix& K, const Eigen::VectorXd& s) {
  SparseMatrix A = K;
  for (int c = 0; c < A.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(A, c); it; ++it) it.valueRef() *= s[it.row()] * s[c];
  return A;
}

/// The shift sigma [rad^2/s^2] of a window: (2 pi target)^2, or slightly
/// below 0 for the lowest modes.
inline double shift_of(const ModeRequest& r, const SparseMatrix& K, const Eigen::VectorXd& m) {
  if (r.lowest) return -1e-8 * gershgorin_bound(K, m);
  const double w = 2.0 * std::numbers::pi * r.target_hz;
  return w * w;
}

/// "the 20 lowest modes" or "100 modes nearest 20000 Hz".
std::string window_name(const ModeRequest& r);

/// The not_converged message: the window, the modes found and what to change.
std::string not_converged(const ModeRequest& r, const char* solver, int found, double sigma);

/// Y += K X for row-major X, Y of w columns (each stored entry of the
/// compressed K one axpy of length w).
void sparse_times_rows(const SparseMatrix& K, const double* X, double* Y, int w);

Modes solve_spectra(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r, ProgressThrottle& progress);
Modes solve_arpack(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r, ProgressThrottle& progress);
Modes solve_block_krylov_schur(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r,
                               ProgressThrottle& progress);

}  // namespace grainwave::modes_internal
