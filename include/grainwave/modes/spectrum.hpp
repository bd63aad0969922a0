#pragma once
// Analyses of the normal modes (PHYSICS.md section 6, modes route): density
// of states, participation ratio, layer-resolved amplitudes, the spectral
// function S(k, f) on plane waves along z, the cut-off weighted mean
// wavenumber, the wave speed, band gaps and the sine-dispersion fit; and the
// same DOS / spectral function without eigenvectors by the kernel
// polynomial method (KPM).
//
// Plane waves along z (standing waves of the fixed-wall chain): for layer
// l = 1..nz and n = 1..nz, in the mass-weighted coordinates y = M^(1/2) phi,
//   psi_n(i, c) = sqrt(m_i / M_l) sqrt(2/(nz+1)) sin(n pi l / (nz+1))
// on the translational component c = z (P) or x (S) of every particle i of
// layer l (M_l: mass of the layer's particles that have DOFs).  The psi_n
// are orthonormal; the angular wavenumber grid is
//   k_n = n pi / ((nz + 1) h) [rad/m],  n = 1..nz,
// i.e. lambda_max = 2 (nz + 1) h = 2 L (a sine transform with the walls).
// The weight of mode phi on k_n is w_n = (psi_n . M^(1/2) phi)^2; for each
// mode sum_n w_n <= 1 (its share in layer-uniform motion of that
// polarisation) and, over a complete set of modes, sum_modes w_n = 1.
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/core/polarisation.hpp"  // P: u_z, S: u_x, shared with the pulse source

namespace grainwave {

/// Frequency grid of nbins equal bins on [0, f_max] [Hz].
struct FrequencyBins {
  double f_max = 0.0;
  int nbins = 0;
  double width() const { return f_max / nbins; }
  double centre(int b) const { return (b + 0.5) * width(); }
  /// Bin of f, or -1 outside [0, f_max).
  int bin(double f) const;
};
FrequencyBins make_bins(double f_max_hz, int nbins);  ///< throws std::invalid_argument unless f_max > 0, nbins >= 1

/// DOS histogram g_b = (modes in bin b) / width [1/Hz], shape (nbins); sum g_b width = modes in [0, f_max).
Eigen::VectorXd dos_histogram(const Eigen::VectorXd& frequency_hz, const FrequencyBins& bins);
/// Gaussian-smoothed DOS g(f) = sum_n exp(-(f-f_n)^2/(2 s^2)) / (sqrt(2 pi) s) [1/Hz] at f_grid [Hz]; s = width_hz > 0.
Eigen::VectorXd dos_gaussian(const Eigen::VectorXd& frequency_hz, const Eigen::VectorXd& f_grid_hz, double width_hz);

/// Participation ratio of each mode, PR = (sum_i A_i)^2 / (N sum_i A_i^2),
/// A_i = sum_c m_c phi_c^2 over the DOFs of particle i, N = particles with
/// DOFs: 1 for uniform motion, ~1/N for one particle.  shape (nmodes).
Eigen::VectorXd participation_ratio(const DofMap& dofs, const Eigen::VectorXd& m, const Eigen::MatrixXd& vectors);

/// Share of each mode's M-norm on each lattice layer l = 1..nz:
/// a(l-1, j) = sum_{DOF c in layer l} m_c phi_cj^2 / sum_c m_c phi_cj^2, shape (nz, nmodes), columns sum to 1.
Eigen::MatrixXd layer_amplitude(const Packing& p, const DofMap& dofs, const Eigen::VectorXd& m,
                                const Eigen::MatrixXd& vectors);

/// The plane-wave basis psi_n (in y = M^(1/2) phi coordinates), shape (ndof, nz).
Eigen::MatrixXd plane_waves(const Packing& p, const DofMap& dofs, const Eigen::VectorXd& m, Polarisation pol);
/// k_n = n pi / ((nz+1) h), n = 1..nz [rad/m], shape (nz).
Eigen::VectorXd wavenumbers(const Packing& p);

/// Plane-wave weights w(n-1, j) = (psi_n . M^(1/2) phi_j)^2, shape (nz, nmodes).
Eigen::MatrixXd plane_wave_weights(const Packing& p, const DofMap& dofs, const Eigen::VectorXd& m,
                                   const Eigen::MatrixXd& vectors, Polarisation pol);

/// S(k_n, f_b) [1/Hz], shape (nz, nbins): sum of w over the modes in bin b
/// divided by the bin width; sum_b S(k_n, f_b) width = 1 for a complete set.
struct SpectralFunction {
  Eigen::VectorXd k;        ///< [rad/m], shape (nk)
  FrequencyBins bins;
  Eigen::MatrixXd S;        ///< [1/Hz], shape (nk, nbins)
};
SpectralFunction spectral_function(const Eigen::VectorXd& k, const Eigen::MatrixXd& weights,
                                   const Eigen::VectorXd& frequency_hz, const FrequencyBins& bins);

/// Cut-off weighted mean wavenumber per frequency bin (PHYSICS.md section 6):
/// coefficients are S(k, f); c = cutoff_factor x mean of all S over the bins
/// with centre <= f_mean_max (all bins when f_mean_max <= 0); per bin the
/// S-weighted mean k over entries above c, NaN where none exceeds c (a gap).
/// shape (nbins) [rad/m].
Eigen::VectorXd mean_wavenumber(const SpectralFunction& s, double cutoff_factor = 6.0, double f_mean_max = 0.0);

/// Straight-line fit w = V k + b through the (mean k, 2 pi f) points with
/// f in [f_lo, f_hi] [Hz] (NaN points skipped).
struct SpeedFit {
  double speed = 0.0;      ///< V [m/s]
  double intercept = 0.0;  ///< b [rad/s]
  double rms = 0.0;        ///< rms residual [rad/s]
  int points = 0;
};
SpeedFit wave_speed(const SpectralFunction& s, const Eigen::VectorXd& mean_k, double f_lo_hz, double f_hi_hz);

/// Intervals [kHz] (lo, hi).
struct Interval {
  double lo_khz = 0.0, hi_khz = 0.0;
};
/// Gaps of plane-wave transmission: maximal runs of bins in which no mode
/// has max_n w_n >= threshold (a mode counts as plane-wave-like when one
/// wavenumber carries at least that share of it).  Bins use mode frequencies.
std::vector<Interval> transmission_gaps(const Eigen::MatrixXd& weights, const Eigen::VectorXd& frequency_hz,
                                        const FrequencyBins& bins, double threshold = 0.1);
/// Upper edge [kHz] of the low-frequency transmission band: the start of the
/// first transmission gap at least min_width_khz wide (narrower empty runs
/// are bins between neighbouring chain modes), or f_max when there is none.
double transmission_band_edge(const std::vector<Interval>& gaps, const FrequencyBins& bins,
                              double min_width_khz = 1.0);
/// Maximal runs of bins with zero modes [kHz].
std::vector<Interval> dos_gaps(const Eigen::VectorXd& frequency_hz, const FrequencyBins& bins);

/// Fit w = w0 |sin(h k / 2)| to points (k [rad/m], w [rad/s]): h by golden
/// section on [h_lo, h_hi] [m] (w0 in closed form for each h), refined by
/// Gauss-Newton on (w0, h); residual =
/// rms(w - fit) / rms(w).
struct SineFit {
  double omega0 = 0.0;  ///< [rad/s]
  double h = 0.0;       ///< [m]
  double residual = 0.0;
};
SineFit fit_sine_dispersion(const Eigen::VectorXd& k, const Eigen::VectorXd& omega, double h_lo, double h_hi);

// ---------------------------------------------------------------- KPM

/// Kernel polynomial method on the scaled A~ = (A - b)/a, A = M^-1/2 K M^-1/2,
/// spectrum mapped into [-1, 1] with a = b = (1 + 1e-3) lambda_G / 2
/// (lambda_G: Gershgorin bound).  Moments mu_m, m = 0..moments-1, with the
/// Jackson kernel; bin contents are integrated exactly over each bin.
struct KpmOptions {
  int moments = 1024;        ///< >= 2; resolution in w^2 ~ pi a / moments
  int random_vectors = 16;   ///< Rademacher vectors for the DOS trace (>= 1)
  std::uint64_t seed = 7;
  bool dos = true;           ///< compute the DOS
  bool spectral = true;      ///< compute S(k, f) (nz deterministic plane-wave vectors)
  Polarisation polarisation = Polarisation::P;
  /// Called with the fraction of the moment recursion done, in (0, 1],
  /// at most ~50 times (every ~2 % of the matrix products), the last time
  /// with 1.0; on the calling thread.  Empty: not called.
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
