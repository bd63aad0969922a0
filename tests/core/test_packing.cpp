// Packings: the FCC crystal and reproducible radii.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"

using namespace grainwave;
using Catch::Matchers::WithinRel;

TEST_CASE("the random generator is the standard's mt19937_64, bit for bit", "[unit][packing]") {
  // The C++ standard fixes the 10000th output of a default-constructed
  // mt19937_64 ([rand.predef]); Random(5489) uses that engine and seed.
  std::mt19937_64 e;
  e.discard(9999);
  CHECK(e() == 9981545732273789042ull);
  Random a(5489), b(5489);
  std::mt19937_64 ref(5489);
  for (int k = 0; k < 5; ++k) CHECK(a.uniform() == double(ref() >> 11) * 0x1.0p-53);
  // Same seed, same packing; another seed, another packing.
  Packing p1 = make_fcc({}), p2 = make_fcc({}), p3 = make_fcc({});
  randomise_radii(p1, 2e-6, 7);
  randomise_radii(p2, 2e-6, 7);
  randomise_radii(p3, 2e-6, 8);
  CHECK(p1.radius == p2.radius);
  CHECK(p1.radius != p3.radius);
  // Radii stay within a0 +- Da, with the uniform distribution's mean and variance.
  double mean = 0, var = 0;
  for (double a : p1.radius) {
    CHECK(std::abs(a - 1e-3) <= 2e-6);
    mean += a - 1e-3;
  }
  mean /= p1.size();
  for (double a : p1.radius) var += (a - 1e-3 - mean) * (a - 1e-3 - mean);
  var /= p1.size() - 1;
  CHECK(std::abs(mean) < 4 * 2e-6 / std::sqrt(3.0 * p1.size()));
  CHECK_THAT(var, WithinRel(4e-12 / 3.0, 0.1));
}

TEST_CASE("FCC geometry: neighbour distance, layer spacing, box", "[unit][packing]") {
  FccSpec s;
  Packing p = make_fcc(s);
  const double d = 2e-3 - 1e-6;
  CHECK(p.size() == std::size_t(4 * 4 * 202));
  CHECK(p.mobile_count() == std::size_t(4 * 4 * 200));
  CHECK_THAT(p.layer_spacing, WithinRel(d / std::numbers::sqrt2, 1e-15));
  CHECK_THAT(p.box.lx, WithinRel(4 * d, 1e-15));
  CHECK_THAT(p.mass[0], WithinRel(8.3776e-6, 1e-4));
  // tc = pi sqrt(m / (2k)) = 2.03e-5 s (docs/theory.md section 1)
  CHECK_THAT(ContactLaw{}.contact_duration(p.mass[0], 1e-6), WithinRel(2.03e-5, 2e-3));
  CHECK_THROWS_AS(make_fcc({2, 4, 10}), std::invalid_argument);
}
