// Tests of the one least-squares line (fit/line.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "grainwave/fit/line.hpp"

using namespace grainwave;

TEST_CASE("line fit: exact line, closed-form residuals, degenerate sets", "[unit][fit]") {
  // points on y = 3 x - 2: slope, intercept exact to round-off, r2 = 1, rms = 0
  std::vector<double> x, y;
  for (int i = 0; i < 7; ++i) {
    x.push_back(0.5 * i);
    y.push_back(3.0 * 0.5 * i - 2.0);
  }
  fit::LineFit f = fit::fit_line(x, y);
  REQUIRE(f.defined);
  CHECK(f.n == 7);
  CHECK(f.slope == Approx(3.0).epsilon(1e-14));
  CHECK(f.intercept == Approx(-2.0).epsilon(1e-14));
  CHECK(f.r2 == Approx(1.0).epsilon(1e-14));
  CHECK(f.rms < 1e-14);
  // x = -1, 0, 1 with y = 0.5 x + 4 + (0, 1, 0): the slope of the line, the
  // intercept + 1/3 and rms = sqrt(2/9) (residuals -1/3, 2/3, -1/3)
  f = fit::fit_line(std::vector<double>{-1.0, 0.0, 1.0}, std::vector<double>{0.5 * -1 + 4, 0.0 + 4 + 1, 0.5 + 4});
  REQUIRE(f.defined);
  CHECK(f.slope == Approx(0.5));
  CHECK(f.intercept == Approx(4.0 + 1.0 / 3.0));
  CHECK(f.rms == Approx(std::sqrt(2.0 / 9.0)));
  // r2 = cov^2 / (var var_y): y symmetric in x has cov = 0
  f = fit::fit_line(std::vector<double>{-1.0, 0.0, 1.0}, std::vector<double>{1.0, 0.0, 1.0});
  CHECK(f.slope == 0.0);
  CHECK(f.r2 == 0.0);
  // constant y: a flat line, r2 = 1 by convention
  f = fit::fit_line(std::vector<double>{1.0, 2.0}, std::vector<double>{5.0, 5.0});
  CHECK(f.slope == 0.0);
  CHECK(f.r2 == 1.0);
  // undefined: one point, or all x equal
  CHECK_FALSE(fit::fit_line(std::vector<double>{1.0}, std::vector<double>{2.0}).defined);
  const fit::LineFit same = fit::fit_line(std::vector<double>{2.0, 2.0, 2.0}, std::vector<double>{1.0, 2.0, 3.0});
  CHECK_FALSE(same.defined);
  CHECK(same.n == 3);
  CHECK(std::isnan(same.slope));
  CHECK_THROWS_AS(fit::fit_line(std::vector<double>{1.0, 2.0}, std::vector<double>{1.0}), std::invalid_argument);
}

TEST_CASE("line fit: swapping the axes inverts the slope of an exact line", "[unit][fit]") {
  // the pulse route fits k on w, the modes route w on k: for exact data both give V
  std::vector<double> k, w;
  for (int i = 1; i <= 9; ++i) {
    k.push_back(20.0 * i);
    w.push_back(180.0 * 20.0 * i);
  }
  const fit::LineFit wk = fit::fit_line(k, w), kw = fit::fit_line(w, k);
  CHECK(wk.slope == Approx(180.0).epsilon(1e-13));
  CHECK(1.0 / kw.slope == Approx(180.0).epsilon(1e-13));
  CHECK(wk.r2 == Approx(kw.r2));
}
