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
