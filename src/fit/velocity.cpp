#include "grainwave/fit/velocity.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>
#include <stdexcept>
#include <utility>

namespace grainwave::fit {

namespace {

/// Derivative at x0 of the least-squares parabola y = a + b u + c u^2,
/// u = (x - x0) / (largest |x - x0|), through the points (x_j, y_j), and its
/// standard error sqrt(s^2 (A^-1)_bb), s^2 = sum r^2 / (n - 3); 4 points or more.
std::pair<double, double> parabola_slope(std::span<const double> x, std::span<const double> y, double x0) {
  double scale = 0.0;
  for (double xi : x) scale = std::max(scale, std::abs(xi - x0));
  double S[5] = {0, 0, 0, 0, 0}, T[3] = {0, 0, 0};
  for (std::size_t j = 0; j < x.size(); ++j) {
    const double u = (x[j] - x0) / scale;
    double p = 1.0;
    for (int e = 0; e < 5; ++e, p *= u) {
      S[e] += p;
      if (e < 3) T[e] += p * y[j];
    }
  }
  // A = [[S0 S1 S2] [S1 S2 S3] [S2 S3 S4]], symmetric; its cofactors give the inverse.
  const double c00 = S[2] * S[4] - S[3] * S[3], c01 = -(S[1] * S[4] - S[3] * S[2]), c02 = S[1] * S[3] - S[2] * S[2];
  const double c11 = S[0] * S[4] - S[2] * S[2], c12 = -(S[0] * S[3] - S[1] * S[2]), c22 = S[0] * S[2] - S[1] * S[1];
  const double det = S[0] * c00 + S[1] * c01 + S[2] * c02;
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  if (!(std::abs(det) > 0.0)) return {nan, nan};
  const double a = (c00 * T[0] + c01 * T[1] + c02 * T[2]) / det;
  const double b = (c01 * T[0] + c11 * T[1] + c12 * T[2]) / det;
  const double c = (c02 * T[0] + c12 * T[1] + c22 * T[2]) / det;
  double ssr = 0.0;
  for (std::size_t j = 0; j < x.size(); ++j) {
    const double u = (x[j] - x0) / scale, r = y[j] - (a + b * u + c * u * u);
    ssr += r * r;
  }
  const double s2 = ssr / double(x.size() - 3);
  return {b / scale, std::sqrt(s2 * c11 / det) / scale};
}

}  // namespace

RidgeVelocity ridge_velocity(const DispersionPoints& ridge, int half_width) {
  if (half_width < 2) throw std::invalid_argument("ridge_velocity: half_width must be >= 2");
  const std::size_t n = ridge.k.size();
  if (ridge.omega.size() != n) throw std::invalid_argument("ridge_velocity: k and omega differ in length");
  for (std::size_t i = 1; i < n; ++i)
    if (!(ridge.k[i] > ridge.k[i - 1])) throw std::invalid_argument("ridge_velocity: k must be increasing");
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  RidgeVelocity v;
  v.half_width = half_width;
  v.k = ridge.k;
  v.frequency.resize(n);
  v.phase.resize(n);
  v.group.assign(n, nan);
  v.group_error.assign(n, nan);
  const std::size_t m = std::size_t(half_width);
  for (std::size_t i = 0; i < n; ++i) {
    v.frequency[i] = ridge.omega[i] / (2.0 * std::numbers::pi);
    v.phase[i] = ridge.omega[i] / ridge.k[i];
    const std::size_t lo = i >= m ? i - m : 0, hi = std::min(n - 1, i + m);
    const std::size_t count = hi - lo + 1;
    if (count < 4) continue;
    const auto [slope, error] =
        parabola_slope({ridge.k.data() + lo, count}, {ridge.omega.data() + lo, count}, ridge.k[i]);
    v.group[i] = slope;
    v.group_error[i] = error;
  }
  return v;
}

MeanGroupVelocity mean_group_velocity(const RidgeVelocity& v, double f_lo, double f_hi) {
  MeanGroupVelocity r;
  double sum = 0.0;
  for (std::size_t i = 0; i < v.group.size(); ++i)
    if (v.frequency[i] >= f_lo && v.frequency[i] <= f_hi && std::isfinite(v.group[i])) {
      sum += v.group[i];
      ++r.points;
    }
  r.value = r.points > 0 ? sum / r.points : std::numeric_limits<double>::quiet_NaN();
  return r;
}

}  // namespace grainwave::fit
