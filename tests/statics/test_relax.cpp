// Statics: relaxation to equilibrium at fixed volume, and the structure of the relaxed packing.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"

using namespace grainwave;
using Catch::Matchers::WithinRel;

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

TEST_CASE("an unconverged relaxation says why and what to change", "[unit][packing]") {
  FccSpec spec;
  spec.nx = spec.ny = 3;
  spec.nz = 4;
  const ContactLaw law;
  SECTION("a tolerance below round-off: no progress, raise force_tolerance") {
    Packing p = make_fcc(spec);
    randomise_radii(p, 2e-6, 1);
    ContactList cl(5e-5);
    cl.build(p);
    RelaxOptions o;
    o.method = RelaxMethod::fire;
    o.force_tolerance = 1e-30;  // far below the ~1e-14 floor of double precision
    o.max_steps = 40000;
    const RelaxReport rep = relax(p, law, cl, o);
    REQUIRE_FALSE(rep.converged);
    INFO("lowest " << rep.lowest_relative_residual << ", in the first half " << rep.lowest_first_half);
    CHECK(rep.finite);
    CHECK(rep.lowest_relative_residual < 1e-10);
    CHECK(rep.lowest_relative_residual > 0.1 * rep.lowest_first_half);
    const std::string why = rep.diagnosis(o.force_tolerance, o.max_steps);
    CHECK_THAT(why, Catch::Matchers::Contains("no progress") && Catch::Matchers::Contains("raise [relax] force_tolerance"));
  }
  SECTION("too few steps: still converging, raise max_steps") {
    Packing p = make_fcc(spec);
    randomise_radii(p, 2e-6, 1);
    ContactList cl(5e-5);
    cl.build(p);
    RelaxOptions o;
    o.method = RelaxMethod::fire;
    o.max_steps = 20;
    const RelaxReport rep = relax(p, law, cl, o);
    REQUIRE_FALSE(rep.converged);
    CHECK(rep.steps == 20);
    CHECK_THAT(rep.diagnosis(o.force_tolerance, o.max_steps), Catch::Matchers::Contains("raise [relax] max_steps"));
  }
  SECTION("a converged relaxation has no diagnosis") {
    RelaxReport rep;
    rep.converged = true;
    CHECK(rep.diagnosis(1e-10, 100).empty());
  }
}

TEST_CASE("method = none takes the packing as it is and reports its forces", "[unit][packing]") {
  FccSpec spec;
  spec.nz = 20;
  Packing p = make_fcc(spec);
  randomise_radii(p, 2e-6, 5);  // far from equilibrium
  const std::vector<Vec3> before = p.u;
  const ContactLaw law;
  ContactList cl(5e-5);
  cl.build(p);
  RelaxOptions o;
  o.method = RelaxMethod::none;
  const RelaxReport rep = relax(p, law, cl, o);
  CHECK(rep.method == "none");
  CHECK(rep.converged);  // nothing is asked of it
  CHECK(rep.steps == 0);
  CHECK(rep.force_evaluations == 1);
  for (std::size_t i = 0; i < p.size(); ++i) CHECK(p.u[i] == before[i]);
  // the residual is the structure's of the unchanged packing: large here
  const Structure s = analyse_structure(p, law, cl);
  CHECK(rep.max_force == s.max_force);
  CHECK(rep.mean_contact_force == s.mean_contact_force);
  CHECK(rep.relative_residual > 1e-3);
  CHECK(relax_method_from_string("none") == RelaxMethod::none);
  CHECK(to_string(RelaxMethod::none) == "none");
}
