// Modal superposition against the integrator: two independent routes to the
// same pulse signals.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "grainwave/modal.hpp"
#include "grainwave/relax.hpp"
#include "grainwave/structure.hpp"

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

double difference(const Setup& x, double v, double dt_divisor, std::int64_t* clapping = nullptr) {
  PulseOptions o;
  o.source.velocity = v;
  o.duration = 6e-4;
  o.dt_divisor = dt_divisor;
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
