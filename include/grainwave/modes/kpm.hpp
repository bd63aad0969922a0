#pragma once
// The DOS and the spectral function S(k, f) of the normal modes without
// eigenvectors, by the kernel polynomial method (docs/theory.md section 8):
// Chebyshev moments of the scaled dynamical matrix, Jackson-damped and
// integrated over the frequency bins of modes/spectrum.hpp.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/core/polarisation.hpp"
#include "grainwave/modes/spectrum.hpp"

namespace grainwave {

/// Kernel polynomial method on the scaled A~ = (A - b)/a, A = M^-1/2 K M^-1/2,
/// spectrum mapped into [-1, 1] with a = b = (1 + 1e-3) lambda_G / 2
/// (lambda_G = gershgorin_bound(K, m) of contact/stiffness.hpp).  Moments
/// mu_m, m = 0..moments-1, with the Jackson kernel; bin contents are
/// integrated exactly over each bin.
struct KpmOptions {
  int moments = 1024;        ///< >= 2; resolution in w^2 ~ pi a / moments
  int random_vectors = 16;   ///< Rademacher vectors for the DOS trace (>= 1)
  std::uint64_t seed = 7;
  bool dos = true;           ///< compute the DOS
  bool spectral = true;      ///< compute S(k, f) (nz deterministic plane-wave vectors)
  Polarisation polarisation = Polarisation::P;
  /// Called with the fraction of the moment recursion done, in (0, 1],
  /// nondecreasing, at most ~50 times (steps of >= 2 %, util/progress.hpp
  /// ProgressThrottle), the last time with 1.0; on the calling thread.
  /// Empty: not called.
  std::function<void(double fraction_done)> progress;
};
struct KpmResult {
  double a = 0.0, b = 0.0;         ///< scaling [rad^2/s^2]
  Eigen::VectorXd dos_moments;     ///< stochastic tr T_m(A~), shape (moments)
  Eigen::MatrixXd spectral_moments;///< psi_n^T T_m(A~) psi_n, shape (nz, moments)
  double seconds = 0.0;
};
/// K, m as for solve_modes (p, dofs for the plane waves).  The moments of one
/// polarisation: the same bits as the corresponding part of
/// kpm_spectrum_moments (each vector's moments do not depend on the others).
KpmResult kpm_moments(const Packing& p, const DofMap& dofs, const SparseMatrix& K, const Eigen::VectorXd& m,
                      const KpmOptions& options = {});

/// All start vectors of the modes stage in one block recursion
/// (docs/theory.md section 8): the DOS's Rademacher vectors, the P and the S
/// plane waves, and unit vectors on every DOF of the particles whose local
/// DOS is wanted.  The vectors are processed in panels of `panel` columns,
/// one after another (each panel its own recursion over all moments), so
/// the memory is two panels of ndof x panel doubles beside the operator; the
/// rows are split into fixed chunks of kpm_chunk_particles block rows run on
/// util/threads.hpp parallel_chunks, the dot products summed per chunk and
/// the chunks in order: the moments do not depend on the thread count, the
/// panel width or which other vectors share a panel.
struct KpmSpectrumOptions {
  int moments = 1024;                        ///< >= 2
  int random_vectors = 16;                   ///< Rademacher vectors of the DOS trace (0: no DOS)
  std::uint64_t seed = 7;                    ///< mt19937_64 seed of the Rademacher vectors
  bool spectral_P = true, spectral_S = true; ///< the nz plane waves of P, of S
  int k_stride = 1;                          ///< of those, n = 1, 1 + k_stride, ... (kpm_strided_count of them)
  std::vector<std::uint32_t> ldos_particles; ///< particles (packing indices, with DOFs) of the local DOS
  int panel = 0;                             ///< vectors per panel: 8, 16 or 32; 0: kpm_default_panel
  /// As KpmOptions::progress, over all panels.
  std::function<void(double fraction_done)> progress;
};
/// The plane waves n = 1, 1 + stride, ... <= nz of a k_stride: their count.
inline int kpm_strided_count(int nz, int stride) { return stride < 1 ? nz : (nz + stride - 1) / stride; }

/// Block rows (particles) per chunk of the row split.
inline constexpr long kpm_chunk_particles = 64;
/// The panel width used when KpmSpectrumOptions::panel is 0.
inline constexpr int kpm_default_panel = 16;

struct KpmSpectrumResult {
  double a = 0.0, b = 0.0;       ///< scaling [rad^2/s^2]
  Eigen::VectorXd dos_moments;   ///< mean over the Rademacher vectors, shape (moments); empty without
  Eigen::MatrixXd spectral_P, spectral_S;  ///< psi_n^T T_m psi_n, shape (nz, moments); empty when not asked
  /// Local DOS moments per DOF of each ldos particle: (1/B) sum over its B
  /// DOFs r of e_r^T T_m(A~) e_r, shape (particles, moments).
  Eigen::MatrixXd ldos_moments;
  std::vector<std::uint32_t> ldos_particles;  ///< as requested
  int panel = 0;                 ///< panel width used
  long vectors = 0;              ///< start vectors in the recursion
  double seconds = 0.0;
  /// The DOS and one polarisation's spectral moments as kpm_moments returns them.
  KpmResult polarisation(Polarisation pol) const;
};
KpmSpectrumResult kpm_spectrum_moments(const Packing& p, const DofMap& dofs, const SparseMatrix& K,
                                       const Eigen::VectorXd& m, const KpmSpectrumOptions& options);

/// `count` particles with DOFs for the typical DOS, evenly spaced in DOF
/// order (block k of nb: floor((k + 1/2) nb / count)); all of them when count >= nb.
std::vector<std::uint32_t> typical_dos_particles(const DofMap& dofs, int count);

/// Typical and arithmetic-mean local DOS per DOF on the bins [1/Hz]
/// (docs/theory.md section 8): rho_i(b) = kpm_binned of particle i's local
/// moments, floored at `floor` = 1e-10 max_b mean(b);
/// mean(b) = <rho_i(b)>, typical(b) = exp(<ln max(rho_i(b), floor)>), the
/// averages over the particles of ldos_moments; typical(b) = 0 where
/// mean(b) <= floor (no states in the bin).
struct TypicalDos {
  Eigen::VectorXd typical, mean;  ///< shape (nbins) [1/Hz]
  double floor = 0.0;             ///< [1/Hz]
};
TypicalDos kpm_typical_dos(const KpmSpectrumResult& r, const FrequencyBins& bins);

/// The same moments from eigenpairs (exact): tr T_m = sum_j T_m(x_j), and
/// sum_j w(n, j) T_m(x_j); for checking KPM against a diagonalisation.
Eigen::VectorXd kpm_moments_from_eigenvalues(const Eigen::VectorXd& omega2, double a, double b, int moments);
Eigen::MatrixXd kpm_moments_from_weights(const Eigen::VectorXd& omega2, const Eigen::MatrixXd& weights, double a,
                                         double b, int moments);
/// Jackson-damped expansion integrated over frequency bins: returns counts
/// per bin / width [1/Hz], shape (nbins) for one moment row.
Eigen::VectorXd kpm_binned(const Eigen::VectorXd& moments, double a, double b, const FrequencyBins& bins);
/// kpm_binned of every row of moments (shape (rows, nbins)), the same bits
/// row by row; the sines of each bin edge computed once for all rows.
Eigen::MatrixXd kpm_binned_rows(const Eigen::MatrixXd& moments, double a, double b, const FrequencyBins& bins);
/// DOS and S(k, f) from KpmResult on the bins (S shape (nz, nbins)).
Eigen::VectorXd kpm_dos(const KpmResult& r, const FrequencyBins& bins);
SpectralFunction kpm_spectral_function(const KpmResult& r, const Eigen::VectorXd& k, const FrequencyBins& bins);

}  // namespace grainwave
