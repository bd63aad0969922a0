// Modal superposition against the integrator: two independent routes to the
// same pulse signals.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "grainwave/crosscheck/compare.hpp"
#include "grainwave/crosscheck/modal.hpp"
#include "grainwave/pulse/run_pulse.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"

using namespace grainwave;

namespace {

struct Setup {
  Packing p;
  ContactList cl{5e-5};
  Structure s;
  DofMap dofs;
  Modes modes;
};

Setup make_setup(double da, int nz) {
  Setup x;
  FccSpec spec;
  spec.nz = nz;
  x.p = make_fcc(spec);
  if (da > 0) randomise_radii(x.p, da, 1);
  x.cl.build(x.p);
  RelaxOptions o;
  o.force_tolerance = 1e-12;
  relax(x.p, ContactLaw{}, x.cl, o);
  x.s = analyse_structure(x.p, ContactLaw{}, x.cl);
  x.dofs = make_dof_map(x.p, false, x.s.rattler);
  const SparseMatrix K = assemble_stiffness(x.p, ContactLaw{}, x.cl, x.dofs, true);
  ModeRequest rq;
  rq.solver = ModeSolver::dense;
  x.modes = solve_modes(K, mass_diagonal(x.p, x.dofs), rq);
  x.modes.throw_if_failed();
  return x;
}

double difference(const Setup& x, double v, double dt_divisor, std::int64_t* clapping = nullptr,
                  bool unilateral = true, Sampling sampling = Sampling::interpolate) {
  PulseOptions o;
  o.source.velocity = v;
  o.duration = 6e-4;
  o.dt_divisor = dt_divisor;
  o.unilateral = unilateral;
  o.sampling = sampling;
  const PulseResult r = run_pulse(x.p, ContactLaw{}, o, &x.cl);
  REQUIRE(r.completed);
  const ModalResponse m = modal_pulse_response(x.p, ContactLaw{}, x.cl, x.dofs, x.modes, o.source, o.duration,
                                               o.record_interval);
  REQUIRE(m.n_samples == r.n_samples);
  if (clapping) *clapping = r.clapping_contacts;
  const int layer = 10;
  return relative_l2_difference(r.sigma_zz, m.sigma_zz, m.n_samples, m.n_layers, layer,
                                r.sigma_zz_static[layer]);
}

}  // namespace

TEST_CASE("modal superposition reproduces the integrator's layer stress (linear contacts)", "[physics][modal]") {
  for (double da : {0.0, 2e-6}) {
    DYNAMIC_SECTION("Da = " << da << " m") {
      const Setup x = make_setup(da, 40);
      REQUIRE(x.s.rattlers == 0);
      // The modal route's static stress is analyse_structure's.
      const ModalResponse m0 = modal_pulse_response(x.p, ContactLaw{}, x.cl, x.dofs, x.modes, SourceOptions{}, 1e-6, 1e-6);
      for (int l = 1; l <= x.p.nz; ++l) CHECK(std::abs(m0.sigma_zz[l] - x.s.sigma_zz[l]) <= 1e-9 * x.s.sigma_zz[l]);
      std::int64_t clap_big = 0, clap_small = 0;
      const double big = difference(x, 1e-2, 50, &clap_big);
      const double small = difference(x, 1e-4, 50, &clap_small);
      const double small_fine = difference(x, 1e-4, 200);
      std::printf("Da = %.0e m: layer-10 sigma_zz relative L2 difference, dt = tc/50: %.3e at v = 0.01 m/s "
                  "(%lld clapping), %.3e at v = 1e-4 m/s (%lld clapping); dt = tc/200, v = 1e-4: %.3e\n",
                  da, big, (long long)clap_big, small, (long long)clap_small, small_fine);
      // At small amplitude no contact claps and the difference is the
      // integrator's O(dt^2) phase error: a four times smaller step gives a
      // ~16 times smaller difference, below 1e-3.
      CHECK(clap_small == 0);
      CHECK(small_fine < small / 8);
      CHECK(small_fine < 1e-3);
      if (clap_big == 0) {
        // No clapping: the packing responds linearly, the relative difference
        // does not depend on the amplitude.
        CHECK(std::abs(big - small) < 0.01 * small);
      } else {
        // Clapping contacts make the large-amplitude response nonlinear.
        CHECK(big > 2 * small);
      }
    }
  }
}

TEST_CASE("bonded contacts isolate clapping: the integrator matches the modal superposition", "[physics][modal]") {
  // Layer-10 sigma_zz, relative L2 difference integrator against modal
  // superposition (linear contacts, 4 x 4 x 40, T = 6e-4 s), dt = tc/200 so
  // that Verlet's phase error (~8e-4) stays below 1e-3.  Bonded contacts
  // (PulseOptions::unilateral = false) are the linear system the modes
  // describe; unilateral contacts clap at v = 0.01 m/s in the polydisperse
  // packing, and the difference is then the nonlinearity of clapping.
  std::printf("| Da [m] | v [m/s] | contacts | dt | clapping contacts | layer-10 sigma_zz rel. L2 difference |\n");
  std::printf("| --- | --- | --- | --- | ---: | ---: |\n");
  auto row = [](double da, double v, const char* kind, double div, std::int64_t clap, double d) {
    std::printf("| %.0e | %.0e | %s | tc/%.0f | %lld | %.3e |\n", da, v, kind, div, (long long)clap, d);
  };
  for (double da : {0.0, 2e-6}) {
    DYNAMIC_SECTION("Da = " << da << " m") {
      const Setup x = make_setup(da, 40);
      std::int64_t clap_bonded = -1, clap_uni = -1, clap_small = -1;
      const double bonded = difference(x, 1e-2, 200, &clap_bonded, false);
      const double uni = difference(x, 1e-2, 200, &clap_uni, true);
      const double small = difference(x, 1e-4, 200, &clap_small, true);
      row(da, 1e-2, "bonded", 200, clap_bonded, bonded);
      row(da, 1e-2, "unilateral", 200, clap_uni, uni);
      row(da, 1e-4, "unilateral", 200, clap_small, small);
      std::fflush(stdout);
      CHECK(clap_bonded == 0);
      CHECK(bonded < 1e-3);
      CHECK(clap_small == 0);
      CHECK(small < 1e-3);
      if (da > 0) {
        // the polydisperse packing claps at v = 0.01 m/s: far from the linear response
        CHECK(clap_uni > 0);
        CHECK(uni > 20 * bonded);
        CHECK(uni > 1e-2);
      } else {
        // the crystal does not clap at this amplitude: unilateral = bonded
        CHECK(clap_uni == 0);
        CHECK(std::abs(uni - bonded) < 1e-3 * bonded);
      }
    }
  }
}

TEST_CASE("bonded contacts: refused for Hertz, no clapping, contacts continue in tension", "[unit][modal][dem]") {
  const Setup x = make_setup(2e-6, 10);
  PulseOptions o;
  o.duration = 2e-4;
  o.unilateral = false;
  ContactLaw hertz;
  hertz.normal = NormalModel::hertz;
  CHECK_THROWS_AS(run_pulse(x.p, hertz, o, &x.cl), std::invalid_argument);
  // A large pulse that would open contacts: bonded, none opens and the
  // energy balance still holds (the law is a spring through zero overlap).
  o.source.velocity = 0.2;
  const PulseResult b = run_pulse(x.p, ContactLaw{}, o, &x.cl);
  REQUIRE(b.completed);
  CHECK(b.clapping_contacts == 0);
  CHECK(b.contacts_final == b.contacts_initial);
  CHECK(b.max_energy_error < 1e-2);
  o.unilateral = true;
  const PulseResult u = run_pulse(x.p, ContactLaw{}, o, &x.cl);
  REQUIRE(u.completed);
  CHECK(u.clapping_contacts > 0);
  // with tangential springs (the Coulomb cap releases them in tension)
  ContactLaw friction;
  friction.tangential = true;
  o.unilateral = false;
  const PulseResult f = run_pulse(x.p, friction, o, &x.cl);
  REQUIRE(f.completed);
  CHECK(f.clapping_contacts == 0);
  CHECK(f.contacts_final == f.contacts_initial);
}

TEST_CASE("interpolated and split-step sampling against the modal superposition", "[physics][modal]") {
  // The two sampling routes of run_pulse (pulse/run_pulse.hpp) follow slightly different
  // trajectories (split steps change the phase error); both are O(dt^2) away
  // from the exact linear response, by about as much.
  const Setup x = make_setup(0.0, 40);
  for (double div : {50.0, 200.0}) {
    const double interp = difference(x, 1e-4, div, nullptr, true, Sampling::interpolate);
    const double split = difference(x, 1e-4, div, nullptr, true, Sampling::split);
    std::printf("Da = 0, v = 1e-4 m/s, dt = tc/%.0f: layer-10 sigma_zz against modal %.3e (interpolated samples), "
                "%.3e (split steps)\n", div, interp, split);
    CHECK(interp < 2 * split);
    CHECK(split < 2 * interp);
    if (div == 200.0) CHECK(interp < 1e-3);
  }
}
