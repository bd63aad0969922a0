#include "grainwave/fit/line.hpp"

#include <cmath>
#include <stdexcept>

namespace grainwave::fit {

LineFit fit_line(std::span<const double> x, std::span<const double> y) {
  if (x.size() != y.size()) throw std::invalid_argument("fit_line: x and y differ in length");
  double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
    syy += y[i] * y[i];
  }
  LineFit r;
  r.n = int(x.size());
  if (r.n < 2) return r;
  const double n = double(r.n);
  const double cov = sxy - sx * sy / n, var = sxx - sx * sx / n, vary = syy - sy * sy / n;
  if (!(var > 0.0)) return r;
  r.defined = true;
  r.slope = cov / var;
  r.intercept = (sy - r.slope * sx) / n;
  r.r2 = vary > 0.0 ? cov * cov / (var * vary) : 1.0;
  double e2 = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double e = y[i] - r.slope * x[i] - r.intercept;
    e2 += e * e;
  }
  r.rms = std::sqrt(e2 / n);
  return r;
}

}  // namespace grainwave::fit
