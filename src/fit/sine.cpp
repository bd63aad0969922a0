#include "grainwave/fit/sine.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace grainwave::fit {

SineDispersionFit fit_sine(std::span<const double> k, std::span<const double> w, double h_guess, double w0_guess) {
  if (k.size() != w.size()) throw std::invalid_argument("fit_sine: k and omega differ in length");
  if (!(h_guess > 0.0)) throw std::invalid_argument("fit_sine: h_guess must be > 0 m");
  SineDispersionFit r;
  r.points = int(k.size());
  if (!k.empty()) {
    r.k_min = *std::min_element(k.begin(), k.end());
    r.k_max = *std::max_element(k.begin(), k.end());
  }
  if (k.size() < 2) return r;
  double w0 = w0_guess > 0.0 ? w0_guess : *std::max_element(w.begin(), w.end());
  double h = h_guess;
  auto cost = [&](double a, double b) {
    double s = 0.0;
    for (std::size_t i = 0; i < k.size(); ++i) {
      const double e = w[i] - a * std::abs(std::sin(b * k[i] / 2.0));
      s += e * e;
    }
    return s;
  };
  double lambda = 1e-3, c = cost(w0, h);
  for (int it = 0; it < 200; ++it) {
    // Normal equations of the Gauss-Newton step, with Marquardt damping.
    double A11 = 0, A12 = 0, A22 = 0, g1 = 0, g2 = 0;
    for (std::size_t i = 0; i < k.size(); ++i) {
      const double x = h * k[i] / 2.0, sn = std::sin(x), sg = sn >= 0 ? 1.0 : -1.0;
      const double j1 = std::abs(sn), j2 = w0 * sg * std::cos(x) * k[i] / 2.0;
      const double e = w[i] - w0 * j1;
      A11 += j1 * j1; A12 += j1 * j2; A22 += j2 * j2;
      g1 += j1 * e; g2 += j2 * e;
    }
    const double B11 = A11 * (1 + lambda), B22 = A22 * (1 + lambda);
    const double det = B11 * B22 - A12 * A12;
    if (!(std::abs(det) > 0.0)) break;
    const double d1 = (B22 * g1 - A12 * g2) / det, d2 = (B11 * g2 - A12 * g1) / det;
    const double cn = cost(w0 + d1, h + d2);
    if (cn < c) {
      w0 += d1;
      h += d2;
      const bool small = std::abs(d1) < 1e-12 * std::abs(w0) && std::abs(d2) < 1e-12 * std::abs(h);
      c = cn;
      lambda = std::max(lambda * 0.3, 1e-12);
      if (small) {
        r.converged = true;
        break;
      }
    } else {
      lambda *= 10.0;
      if (lambda > 1e12) {
        r.converged = true;  // no further decrease possible: at the minimum within round-off
        break;
      }
    }
  }
  r.omega0 = w0;
  r.h = h;
  r.residual = std::sqrt(c / double(k.size())) / w0;
  return r;
}

SineDispersionFit fit_ridge_sine(const DispersionPoints& ridge, double h_guess) {
  if (ridge.k.size() < 3) return {};
  return fit_sine(ridge.k, ridge.omega, h_guess);
}

}  // namespace grainwave::fit
