// Packings: the FCC crystal, reproducible radii, relaxation, structure.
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

TEST_CASE("monodisperse 4x4x200: C = 12, equilibrium, sigma_zz0 = 2 sqrt(2) k delta / d^2", "[physics][packing]") {
  Packing p = make_fcc({});
  const ContactLaw law;
  ContactList cl(5e-5);
  cl.build(p);
  // The generated lattice is off equilibrium only by the round-off of the
  // stored positions (~3e-17 m, i.e. forces ~1e-11 N); relax it to 1e-12 of
  // the contact force.  (The floor of double precision is ~7e-14 N: the
  // round-off of |r_ij| ~ 2e-19 m times k, summed over 12 contacts.)
  RelaxOptions o;
  o.force_tolerance = 1e-12;
  const RelaxReport rep = relax(p, law, cl, o);
  REQUIRE(rep.converged);
  const Structure s = analyse_structure(p, law, cl);
  INFO("max force " << s.max_force << " N");
  CHECK(s.coordination == 12.0);
  CHECK(s.rattlers == 0);
  CHECK(s.max_force < 1e-12 * law.k * 1e-6);
  const double d = 2e-3 - 1e-6;
  const double sigma0 = 2 * std::numbers::sqrt2 * law.k * 1e-6 / (d * d);
  CHECK_THAT(sigma0, WithinRel(70781.44, 1e-6));
  for (int l = 1; l <= p.nz; ++l) CHECK_THAT(s.sigma_zz[l], WithinRel(sigma0, 1e-9));
  for (int l = 1; l <= p.nz; ++l) CHECK(std::abs(s.sigma_xz[l]) < 1e-9 * sigma0);
}

TEST_CASE("polydisperse packings relax to the force tolerance, every contact law", "[physics][packing]") {
  struct Run { const char* name; NormalModel model; bool tangential; };
  for (const Run run : {Run{"linear", NormalModel::linear, false}, Run{"hertz", NormalModel::hertz, false},
                        Run{"friction", NormalModel::linear, true}}) {
    DYNAMIC_SECTION(run.name) {
      FccSpec spec;
      spec.nz = 40;
      Packing p = make_fcc(spec);
      randomise_radii(p, 2e-6, 3);
      ContactLaw law;
      law.normal = run.model;
      law.tangential = run.tangential;
      ContactList cl(5e-5);
      cl.build(p);
      const RelaxReport rep = relax(p, law, cl, {});
      REQUIRE(rep.converged);
      const Structure s = analyse_structure(p, law, cl);
      CHECK(s.max_force < 1e-10 * s.mean_contact_force);
      // Disorder opens contacts; the packing stays far above isostaticity.
      CHECK(s.coordination < 11.0);
      CHECK(s.coordination > (run.tangential ? 4.0 : 6.0));
      if (run.tangential) {
        // Frictional equilibrium: torques vanish too.
        CHECK(rep.max_torque < 1e-10 * s.mean_contact_force * 1e-3);
      }
    }
  }
}

TEST_CASE("rattlers are removed recursively", "[unit][packing]") {
  FccSpec spec;
  spec.nz = 6;
  Packing p = make_fcc(spec);
  // Shrink one particle so it loses all contacts: a rattler with 0 contacts.
  const std::size_t r = 16 * 3 + 5;
  p.radius[r] = 0.99e-3;
  p.update_masses();
  ContactList cl(5e-5);
  cl.build(p);
  Structure s = analyse_structure(p, ContactLaw{}, cl);
  CHECK(s.contacts_per_particle[r] == 0);
  CHECK(s.rattler[r] == 1);
  CHECK(s.rattlers == 1);
  // With the rule raised to 12, the one missing contact cascades through
  // the whole packing (every particle then has < 12 backbone contacts).
  Structure all = analyse_structure(p, ContactLaw{}, cl, 12);
  CHECK(all.rattlers == p.mobile_count());
  // The coordination excludes nothing: 12 neighbours lost one contact each.
  CHECK_THAT(s.coordination, WithinRel((12.0 * p.mobile_count() - 12 - 12) / p.mobile_count(), 1e-12));
}
