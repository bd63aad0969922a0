#pragma once
// Analyses of the normal modes (docs/theory.md section 8, modes route):
// density of states, participation ratio, layer-resolved amplitudes, the
// spectral function S(k, f) on plane waves along z, its cut-off weighted mean
// wavenumber and the wave speed.  The fits and gap rules are fit/'s
// (fit/kf_map.hpp, fit/line.hpp, fit/gaps.hpp); the same DOS and S(k, f)
// without eigenvectors, by the kernel polynomial method, are modes/kpm.hpp.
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
#include "grainwave/core/polarisation.hpp"  // P: u_z, S: u_x, shared with the pulse source
#include "grainwave/fit/gaps.hpp"
#include "grainwave/fit/kf_map.hpp"  // FrequencyBins, make_bins
#include "grainwave/fit/sine.hpp"
#include "grainwave/fit/velocity.hpp"
#include "grainwave/modes/eigensolver.hpp"

namespace grainwave {

/// DOS histogram g_b = (modes in bin b) / width [1/Hz], shape (nbins); sum g_b width = modes in [0, f_max).
Eigen::VectorXd dos_histogram(const Eigen::VectorXd& frequency_hz, const FrequencyBins& bins);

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
/// S as a (k, f) map of fit/kf_map.hpp on the bin centres `centres`
/// (s.bins.centres(), kept alive by the caller).
fit::KfMapView kf_map(const SpectralFunction& s, const std::vector<double>& centres);

/// Cut-off weighted mean wavenumber per frequency bin (docs/theory.md
/// section 8), fit::mean_wavenumber on S(k, f): c = cutoff_factor x mean of
/// all S over the first nb = clamp(int(f_mean_max / width), 1, nbins) bins
/// (all bins when f_mean_max <= 0); per bin the S-weighted mean k over
/// entries above c, NaN where none exceeds c (a gap).  shape (nbins) [rad/m].
Eigen::VectorXd mean_wavenumber(const SpectralFunction& s, double cutoff_factor = 6.0, double f_mean_max = 0.0);

/// Straight-line fit w = V k + b (fit::fit_line) through the (mean k, 2 pi f)
/// points with bin centres f in [f_lo, f_hi] [Hz] (NaN points skipped);
/// all zero but points when the line is undefined (fewer than 2 points, or
/// all mean k equal).
struct SpeedFit {
  double speed = 0.0;      ///< V [m/s]
  double intercept = 0.0;  ///< b [rad/s]
  double rms = 0.0;        ///< rms residual [rad/s]
  int points = 0;
};
SpeedFit wave_speed(const SpectralFunction& s, const Eigen::VectorXd& mean_k, double f_lo_hz, double f_hi_hz);

/// The dispersion ridge of S(k, f) and what both routes take from a ridge
/// (docs/theory.md sections 8 and 13): fit::ridge on kf_map(s) (per k, the
/// frequency of the largest S, refined by a log-parabola; k columns whose
/// maximum is below cutoff_factor x the mean of all S are left out), the
/// sine fit of it (fit::fit_ridge_sine, h started from the k grid,
/// h = pi / ((nz + 1) k_1)) and its phase and group velocities
/// (fit::ridge_velocity).
struct RidgeAnalysis {
  fit::DispersionPoints ridge;   ///< k [rad/m], omega [rad/s]
  fit::SineDispersionFit sine;   ///< not fitted below 3 ridge points
  fit::RidgeVelocity velocity;
};
/// `layers`: nz, the mobile layers whose wavenumbers k_n = n pi / ((nz + 1) h)
/// s.k samples (0: s.k is the whole grid, nz = s.k.size()); the fit's first
/// guess of h is pi / ((nz + 1) s.k[0]), s.k[0] being k_1.
RidgeAnalysis ridge_analysis(const SpectralFunction& s, double cutoff_factor = 6.0, long layers = 0);

}  // namespace grainwave
