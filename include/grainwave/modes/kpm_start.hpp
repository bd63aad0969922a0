#pragma once
// The start vectors of the kernel polynomial method's block recursion
// (modes/kpm.hpp kpm_spectrum_moments, docs/theory.md section 8), shared by
// the serial recursion and the distributed one (src/mpi/kpm.cpp): which
// vectors, in which order, their entries row by row, and how the moments of
// the columns become the result.  The same column gives the same entries on
// any rank and in any panel.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/core/packing.hpp"
#include "grainwave/modes/kpm.hpp"

namespace grainwave {

/// One start vector of the block recursion.
struct StartColumn {
  enum Kind { plane_P, plane_S, random, unit } kind;
  long index;  ///< plane wave n - 1, random vector r, or DOF row
};

/// What the start vectors are made of: the plane waves' amplitudes (the
/// expressions of modes/spectrum.cpp plane_waves, so the same bits) and the
/// Rademacher signs, draw i * R + r of mt19937_64(seed) for row i, vector r.
class StartVectors {
 public:
  StartVectors(const Packing& p, const DofMap& dofs, const Eigen::VectorXd& m, int random, std::uint64_t seed);
  /// Column cc of the row-major panel X (width W) from `col`, rows [r0, r1)
  /// of the vector (r1 < 0: all) into panel rows 0, 1, ...
  void fill(const StartColumn& col, double* X, int W, int cc, long r0 = 0, long r1 = -1) const;

 private:
  int nz_, random_;
  std::vector<int> layer_;
  std::vector<double> amp_P_, amp_S_;
  std::vector<std::uint8_t> on_P_, on_S_;
  std::vector<std::uint64_t> bits_;
};

/// The checks of the options every route makes before any work (moments
/// >= 2, random_vectors >= 0, a panel of 8, 16 or 32 vectors; throws
/// std::invalid_argument); returns the panel width (kpm_default_panel for 0).
int kpm_panel_width(const KpmSpectrumOptions& o);

/// The moments of start column `row` from the column sums of Chebyshev step
/// j of its panel (docs/theory.md section 8): j = 0 (T_1 = A~ T_0) gives
/// mu_0 = <T_0, T_0> (xx), mu_1 = <T_1, T_0> (zx), mu_2 = 2 <T_1, T_1> - mu_0
/// (zz); step j >= 1 (T_(j+1)) gives mu_(2j+1) = 2 <T_(j+1), T_j> - mu_1 and
/// mu_(2j+2) = 2 <T_(j+1), T_(j+1)> - mu_0, those below mu.cols().
inline void kpm_step_moments(Eigen::MatrixXd& mu, long row, int j, double zx, double zz, double xx) {
  const long M = mu.cols();
  if (j == 0) {
    mu(row, 0) = xx;
    if (M > 1) mu(row, 1) = zx;
    if (M > 2) mu(row, 2) = 2.0 * zz - xx;
    return;
  }
  mu(row, 2 * j + 1) = 2.0 * zx - mu(row, 1);
  if (2 * j + 2 < M) mu(row, 2 * j + 2) = 2.0 * zz - mu(row, 0);
}

/// The columns of the recursion in result order: the P plane waves, the S
/// plane waves (n = 1, 1 + k_stride, ...), the Rademacher vectors, the unit
/// vectors of each DOF of the local-DOS particles.  Throws
/// std::invalid_argument on a k_stride < 1 or a particle without DOFs.
std::vector<StartColumn> kpm_start_columns(const Packing& p, const DofMap& dofs, const KpmSpectrumOptions& o);

/// The result's moments from mu (one row per column of kpm_start_columns,
/// `moments` columns): spectral_P, spectral_S, the mean over the random
/// vectors, the local DOS per DOF of each particle.
void kpm_collect(const Eigen::MatrixXd& mu, const Packing& p, const DofMap& dofs, const KpmSpectrumOptions& o,
                 KpmSpectrumResult& r);

}  // namespace grainwave
