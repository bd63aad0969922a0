// Tests of the sample stencil of Sampling::interpolate (pulse/stencil.hpp):
// which grid frames a sample uses, and the Lagrange weights against closed
// forms (polynomials up to degree 5 exactly, the degree-6 remainder).
#include <catch2/catch.hpp>
#include <cmath>

#include "grainwave/pulse/stencil.hpp"

using namespace grainwave;

TEST_CASE("a sample on a grid time is that grid frame, uninterpolated", "[unit][pulse]") {
  // t_s = 7 * 1e-6 s on the grid of dt = 2e-7 s: frame 35 (7e-6 / 2e-7 in floating point lies within 1e-9 of 35)
  const SampleStencil st = sample_stencil(7, 1e-6, 2e-7);
  CHECK(st.on_grid);
  CHECK(st.k0 == 35);
  CHECK(st.last == 35);
  CHECK(st.floor == 35);
  CHECK(st.points() == 1);
  CHECK(st.w[0] == 1.0);
  const SampleStencil zero = sample_stencil(0, 1e-6, 3e-7);
  CHECK(zero.on_grid);
  CHECK(zero.k0 == 0);
}

TEST_CASE("the stencil is centred on the sample, one-sided near t = 0", "[unit][pulse]") {
  const double dt = 3e-7, interval = 1e-6;
  for (long s = 1; s <= 40; ++s) {
    const SampleStencil st = sample_stencil(s, interval, dt);
    const double g = double(s) * interval / dt;  // t_s / dt
    INFO("sample " << s << ", t_s / dt = " << g);
    if (s % 3 == 0) {  // t_s / dt = 10 s / 3 is an integer: the grid frame
      CHECK(st.on_grid);
      CHECK(st.k0 == std::lround(g));
      continue;
    }
    REQUIRE_FALSE(st.on_grid);
    CHECK(st.floor == long(std::floor(g)));
    CHECK(st.points() == 6);
    CHECK(st.last == st.k0 + 5);
    CHECK(st.k0 == (st.floor >= 2 ? st.floor - 2 : 0));
    CHECK(st.x == Approx(g - double(st.k0)).epsilon(1e-15));
    CHECK(st.x >= 0.0);
    CHECK(st.x < 5.0);
  }
}

TEST_CASE("the stencil's weights interpolate polynomials up to degree 5 exactly", "[unit][pulse]") {
  // Lagrange interpolation through the 6 nodes 0..5 reproduces every
  // polynomial of degree <= 5; for x^6 it errs by exactly prod_q (x - q).
  const double dt = 3e-7, interval = 1e-6;
  for (long s : {1L, 2L, 5L, 17L, 40L}) {  // t_s / dt = 10 s / 3, off the grid
    const SampleStencil st = sample_stencil(s, interval, dt);
    const double x = st.x;
    INFO("sample " << s << ", x = " << x);
    for (int degree = 0; degree <= 6; ++degree) {
      double interpolant = 0.0;
      for (int q = 0; q < st.points(); ++q) interpolant += st.w[q] * std::pow(double(q), degree);
      double remainder = 0.0;
      if (degree == 6) {
        remainder = 1.0;
        for (int q = 0; q < 6; ++q) remainder *= x - q;
      }
      const double exact = std::pow(x, degree);
      CHECK(interpolant == Approx(exact - remainder).margin(1e-12 * std::pow(5.0, degree)));
      if (degree == 6) CHECK(std::abs(remainder) > 1e-3);  // x^6 itself is not reproduced
    }
  }
}
