#pragma once
// Phase and group velocity along a dispersion ridge (docs/theory.md
// section 13), the same code for both routes: the ridge (k_i, w_i) of
// fit::ridge (fit/kf_map.hpp) on the modes route's S(k, f) or on the pulse
// route's |Y(k, f)|.
#include <vector>

#include "grainwave/fit/kf_map.hpp"

namespace grainwave::fit {

/// Per ridge point i (k increasing, as fit::ridge gives them):
///   phase       v_p,i = w_i / k_i,
///   group       v_g,i = dw/dk at k_i of the least-squares parabola
///               w = a + v_g (k - k_i) + c (k - k_i)^2 through the ridge
///               points i - m .. i + m (m = half_width; the window is cut at
///               the ends of the ridge and needs 4 points or more, else NaN);
///               on a symmetric window of equally spaced k this is the
///               slope of the straight line through them,
///   group_error its standard error, sqrt(s^2 (A^-1)_vv), s^2 = sum r^2 / (n - 3),
///               r the residuals of the n points about the parabola, A the
///               normal matrix: the scatter of the ridge, not the bias
///               (w''' dk^2 (sum j^4) / (6 sum j^2) for a symmetric window).
/// Arrays of the ridge's length; f_i = w_i / (2 pi).
struct RidgeVelocity {
  int half_width = 3;
  std::vector<double> frequency;    ///< [Hz]
  std::vector<double> k;            ///< [rad/m]
  std::vector<double> phase;        ///< [m/s]
  std::vector<double> group;        ///< [m/s]
  std::vector<double> group_error;  ///< [m/s]
};

/// Throws std::invalid_argument unless half_width >= 2, k and omega have
/// the same length and k is increasing.
RidgeVelocity ridge_velocity(const DispersionPoints& ridge, int half_width = 3);

/// Mean of the group velocities of the points with frequency in
/// [f_lo, f_hi] [Hz] (finite values only), with the number used; NaN and
/// 0 when none.
struct MeanGroupVelocity {
  double value = 0.0;  ///< [m/s]
  int points = 0;
};
MeanGroupVelocity mean_group_velocity(const RidgeVelocity& v, double f_lo_hz, double f_hi_hz);

}  // namespace grainwave::fit
