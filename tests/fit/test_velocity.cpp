// Tests of the phase and group velocity along a ridge (fit/velocity.hpp)
// against the sine law of the layer chain, whose velocities are closed forms.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "grainwave/fit/velocity.hpp"

using namespace grainwave;

namespace {

constexpr double pi = std::numbers::pi;

/// The ridge of a fixed-wall chain of nz layers: k_n = n pi / ((nz + 1) h), w = w0 sin(h k / 2).
fit::DispersionPoints sine_ridge(int nz, double w0, double h) {
  fit::DispersionPoints r;
  for (int n = 1; n <= nz; ++n) {
    r.k.push_back(n * pi / ((nz + 1) * h));
    r.omega.push_back(w0 * std::sin(h * r.k.back() / 2));
  }
  return r;
}

}  // namespace

TEST_CASE("ridge velocities: a sine ridge gives w/k and (w0 h / 2) cos(h k / 2)", "[unit][fit]") {
  const int nz = 200;
  const double w0 = 2 * pi * 49e3, h = 1.414e-3, V = w0 * h / 2, dk = pi / ((nz + 1) * h);
  const fit::DispersionPoints r = sine_ridge(nz, w0, h);
  const fit::RidgeVelocity v = fit::ridge_velocity(r);
  REQUIRE(v.k.size() == std::size_t(nz));
  CHECK(v.half_width == 3);
  // The least-squares slope at the centre of 7 equally spaced points of a
  // smooth w(k) is w'(k) + w'''(k) dk^2 (sum j^4) / (6 sum j^2) + O(dk^4),
  // sums over j = -3..3 (196 / 28): for the sine law w''' = -(h / 2)^2 w', so
  // v_g = w' (1 - (7 / 6) (h dk / 2)^2).
  const double bias = 7.0 / 6.0 * (h * dk / 2) * (h * dk / 2);
  for (int i = 0; i < nz; ++i) {
    const double k = r.k[std::size_t(i)], exact_group = V * std::cos(h * k / 2);
    CHECK(v.frequency[std::size_t(i)] == Approx(w0 * std::sin(h * k / 2) / (2 * pi)).epsilon(1e-14));
    CHECK(v.phase[std::size_t(i)] == Approx(w0 * std::sin(h * k / 2) / k).epsilon(1e-14));
    if (i >= 3 && i + 3 < nz) {
      CHECK(std::abs(v.group[std::size_t(i)] - exact_group * (1 - bias)) < 1e-7 * V);
      CHECK(v.group_error[std::size_t(i)] < bias * V);  // residuals of the w''' term only, of the size of the bias
    } else {
      // the window cut at the ends: 4 to 6 points, one-sided, error O(dk^2 w''')
      CHECK(std::abs(v.group[std::size_t(i)] - exact_group) < 20 * bias * V);
    }
  }
  // Long-wavelength limit: both velocities tend to V.
  CHECK(v.phase.front() == Approx(V).epsilon(1e-4));
  CHECK(v.group[0] == Approx(V).epsilon(1e-3));
  const fit::MeanGroupVelocity low = fit::mean_group_velocity(v, 0.0, 0.05 * w0 / (2 * pi));
  CHECK(low.points >= 5);
  CHECK(low.value == Approx(V).epsilon(1e-3));
  CHECK(std::isnan(fit::mean_group_velocity(v, 1e9, 2e9).value));
}

TEST_CASE("ridge velocities: a straight ridge exactly, the slope's error against known noise", "[unit][fit]") {
  fit::DispersionPoints line;
  for (int n = 1; n <= 30; ++n) {
    line.k.push_back(10.0 * n);
    line.omega.push_back(175.0 * line.k.back() + 300.0);
  }
  const fit::RidgeVelocity v = fit::ridge_velocity(line);
  for (std::size_t i = 0; i < v.k.size(); ++i) {
    CHECK(v.group[i] == Approx(175.0).epsilon(1e-12));
    CHECK(v.group_error[i] < 1e-9);
    CHECK(v.phase[i] == Approx(175.0 + 300.0 / v.k[i]).epsilon(1e-14));
  }
  // Uniform noise of standard deviation s on w: the slope at the centre of 7
  // points spaced dk has standard deviation s / (dk sqrt(28)); the
  // estimate's square averages to that squared, and |deviation| / error
  // follows Student's t with 7 - 3 = 4 degrees of freedom (median 0.741).
  const int nz = 400;
  const double w0 = 2 * pi * 49e3, h = 1.414e-3, dk = pi / ((nz + 1) * h), s = 2 * pi * 50.0;
  fit::DispersionPoints noisy = sine_ridge(nz, w0, h);
  std::uint64_t state = 12345;
  for (double& w : noisy.omega) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const double u = double(state >> 11) / double(1ULL << 53);  // [0, 1)
    w += s * std::sqrt(12.0) * (u - 0.5);
  }
  const fit::RidgeVelocity vn = fit::ridge_velocity(noisy);
  double mean_se2 = 0.0;
  std::vector<double> t;
  for (int i = 3; i + 3 < nz; ++i) {
    const double exact = w0 * h / 2 * std::cos(h * noisy.k[std::size_t(i)] / 2);
    mean_se2 += vn.group_error[std::size_t(i)] * vn.group_error[std::size_t(i)] / (nz - 6);
    t.push_back(std::abs(vn.group[std::size_t(i)] - exact) / vn.group_error[std::size_t(i)]);
  }
  const double expected_se2 = s * s / (28 * dk * dk);
  CHECK(mean_se2 == Approx(expected_se2).epsilon(0.3));
  std::nth_element(t.begin(), t.begin() + long(t.size() / 2), t.end());
  const double median = t[t.size() / 2];
  CHECK(median > 0.5);
  CHECK(median < 1.1);
  // Refusals.
  CHECK_THROWS_AS(fit::ridge_velocity(line, 1), std::invalid_argument);
  fit::DispersionPoints bad = line;
  bad.k[3] = bad.k[2];
  CHECK_THROWS_AS(fit::ridge_velocity(bad), std::invalid_argument);
  bad = line;
  bad.omega.pop_back();
  CHECK_THROWS_AS(fit::ridge_velocity(bad), std::invalid_argument);
  // Three points: phase only.
  fit::DispersionPoints three{{1.0, 2.0, 4.0}, {3.0, 5.0, 6.0}};
  const fit::RidgeVelocity v3 = fit::ridge_velocity(three);
  CHECK(v3.phase[1] == 2.5);
  CHECK(std::isnan(v3.group[0]));
  CHECK(std::isnan(v3.group_error[2]));
}
