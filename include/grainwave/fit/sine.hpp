#pragma once
// One fit of the sine dispersion of a chain of layers, w = w0 |sin(h k / 2)|
// (docs/theory.md sections 9 and 10), to points (k, w) of a dispersion
// ridge: fit::ridge of fit/kf_map.hpp on the pulse route's map or any
// other (k, f) map (the modes route's S(k, f)), or any (k, w) set.
#include <span>

#include "grainwave/fit/kf_map.hpp"

namespace grainwave::fit {

/// Least-squares fit of w = w0 |sin(h k / 2)|: Levenberg-Marquardt in (w0, h)
/// from (omega0_guess, h_guess), at most 200 steps; converged when a step
/// changes both by less than 1e-12 relative, or when no step lowers the cost
/// any more (the minimum within round-off).
struct SineDispersionFit {
  double omega0 = 0.0;    ///< w0 [rad/s] (f0 = w0 / 2 pi)
  double h = 0.0;         ///< layer spacing [m]
  double residual = 0.0;  ///< rms(w_i - fit_i) / w0
  int points = 0;
  double k_min = 0.0, k_max = 0.0;  ///< range of the points' k [rad/m] (0 without points)
  bool converged = false;
  double speed() const { return omega0 * h / 2.0; }  ///< long-wavelength speed V = w0 h / 2 [m/s]
};
/// k [rad/m], omega [rad/s] of the same length; h_guess [m] > 0; omega0_guess
/// 0 -> max(omega).  Fewer than 2 points: nothing fitted (points set only).
SineDispersionFit fit_sine(std::span<const double> k, std::span<const double> omega, double h_guess,
                           double omega0_guess = 0.0);

/// The fit of a dispersion ridge (fit::ridge), the same rule on both routes:
/// fit_sine(ridge.k, ridge.omega, h_guess) when the ridge has 3 points or
/// more; fewer: nothing fitted (a default SineDispersionFit, points 0).
SineDispersionFit fit_ridge_sine(const DispersionPoints& ridge, double h_guess);

}  // namespace grainwave::fit
