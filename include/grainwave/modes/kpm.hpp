#pragma once
// The DOS and the spectral function S(k, f) of the normal modes without
// eigenvectors, by the kernel polynomial method (docs/theory.md section 8):
// Chebyshev moments of the scaled dynamical matrix, Jackson-damped and
// integrated over the frequency bins of modes/spectrum.hpp.
#include <Eigen/Core>
#include <cstdint>
#include <functional>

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
/// K, m as for solve_modes (p, dofs for the plane waves).
KpmResult kpm_moments(const Packing& p, const DofMap& dofs, const SparseMatrix& K, const Eigen::VectorXd& m,
                      const KpmOptions& options = {});
/// The same moments from eigenpairs (exact): tr T_m = sum_j T_m(x_j), and
/// sum_j w(n, j) T_m(x_j); for checking KPM against a diagonalisation.
Eigen::VectorXd kpm_moments_from_eigenvalues(const Eigen::VectorXd& omega2, double a, double b, int moments);
Eigen::MatrixXd kpm_moments_from_weights(const Eigen::VectorXd& omega2, const Eigen::MatrixXd& weights, double a,
                                         double b, int moments);
/// Jackson-damped expansion integrated over frequency bins: returns counts
/// per bin / width [1/Hz], shape (nbins) for one moment row.
Eigen::VectorXd kpm_binned(const Eigen::VectorXd& moments, double a, double b, const FrequencyBins& bins);
/// DOS and S(k, f) from KpmResult on the bins (S shape (nz, nbins)).
Eigen::VectorXd kpm_dos(const KpmResult& r, const FrequencyBins& bins);
SpectralFunction kpm_spectral_function(const KpmResult& r, const Eigen::VectorXd& k, const FrequencyBins& bins);

}  // namespace grainwave
