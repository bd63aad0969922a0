// Tests of the sine-dispersion fit (fit/sine.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "grainwave/fit/sine.hpp"

using namespace grainwave;

TEST_CASE("sine-dispersion fit: exact chain data, a far start, too few points", "[unit][fit]") {
  const double pi = std::numbers::pi, w0 = 2 * pi * 48e3, h = 1.414e-3;
  std::vector<double> k, w;
  for (int n = 1; n <= 40; ++n) {
    k.push_back(n * pi / (41 * h));
    w.push_back(w0 * std::abs(std::sin(h * k.back() / 2)));
  }
  // from h 25 % off and w0 = max(w): converges to the data's (w0, h)
  const fit::SineDispersionFit f = fit::fit_sine(k, w, 1.25 * h);
  CHECK(f.converged);
  CHECK(f.points == 40);
  CHECK(f.omega0 == Approx(w0).epsilon(1e-10));
  CHECK(f.h == Approx(h).epsilon(1e-10));
  CHECK(f.residual < 1e-10);
  CHECK(f.speed() == Approx(w0 * h / 2).epsilon(1e-10));
  // a residual of a known size: w scaled by (1 + e (-1)^n) has rms/w0 ~ e sin / sqrt 2
  std::vector<double> wn = w;
  for (std::size_t i = 0; i < wn.size(); ++i) wn[i] *= 1.0 + 1e-3 * (i % 2 ? 1.0 : -1.0);
  const fit::SineDispersionFit g = fit::fit_sine(k, wn, h, w0);
  CHECK(g.residual > 2e-4);
  CHECK(g.residual < 1e-3);
  // fewer than 2 points: nothing fitted
  const fit::SineDispersionFit one = fit::fit_sine(std::vector<double>{1.0}, std::vector<double>{2.0}, h);
  CHECK(one.points == 1);
  CHECK_FALSE(one.converged);
  CHECK(one.omega0 == 0.0);
  CHECK_THROWS_AS(fit::fit_sine(k, std::vector<double>{1.0}, h), std::invalid_argument);
  CHECK_THROWS_AS(fit::fit_sine(k, w, 0.0), std::invalid_argument);
}
