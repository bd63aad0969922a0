#pragma once
// One least-squares straight line y = slope x + intercept (docs/theory.md
// sections 8 and 10).  It is the fit behind the modes route's wave speed
// (w on the mean k, src/modes/spectrum.cpp wave_speed), the pulse route's (the
// mean k on w, src/pulse/analysis.cpp wave_speed) and the decay of the pulse with
// depth (ln |X| on the layer, src/pulse/analysis.cpp transmission).
#include <limits>
#include <span>

namespace grainwave::fit {

/// Least squares through n points, from the sums in the order of the points:
///   cov = S_xy - S_x S_y / n,  var = S_xx - S_x^2 / n,  var_y = S_yy - S_y^2 / n,
///   slope = cov / var,  intercept = (S_y - slope S_x) / n,
///   r2 = cov^2 / (var var_y) (1 when var_y = 0),  rms = sqrt(sum (y - slope x - intercept)^2 / n).
/// With n < 2 or var <= 0 (all x equal) the line is undefined: defined is
/// false and slope, intercept, r2, rms are NaN.
struct LineFit {
  double slope = std::numeric_limits<double>::quiet_NaN();
  double intercept = std::numeric_limits<double>::quiet_NaN();
  double r2 = std::numeric_limits<double>::quiet_NaN();   ///< coefficient of determination
  double rms = std::numeric_limits<double>::quiet_NaN();  ///< rms residual, unit of y
  int n = 0;                                              ///< points
  bool defined = false;
};
/// x and y have the same length (std::invalid_argument otherwise).
LineFit fit_line(std::span<const double> x, std::span<const double> y);

}  // namespace grainwave::fit
