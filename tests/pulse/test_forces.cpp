// Tests of the DEM force loops (src/pulse/forces): the specialised loops
// against compute_forces and the reference loop, and the instruction-set
// versions against each other, to the bit.
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <unistd.h>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/io/h5.hpp"
#include "grainwave/io/pulse_file.hpp"
#include "grainwave/pulse/analysis.hpp"
#include "grainwave/pulse/integrator.hpp"
#include "grainwave/pulse/run_pulse.hpp"
#include "grainwave/pulse/stability.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"
#include "grainwave/util/simd.hpp"
#include "support/fixtures.hpp"

using namespace grainwave;
using namespace grainwave::test;

TEST_CASE("specialised force loop gives the forces of compute_forces", "[unit][dem]") {
  for (NormalModel model : {NormalModel::linear, NormalModel::hertz})
    for (bool tangential : {false, true}) {
      ContactLaw law;
      law.normal = model;
      law.tangential = tangential;
      law.mu = 0.05;  // small, so that some contacts slide
      Packing p = disordered(11);
      ContactList a(0.05e-3);
      a.build(p);
      ContactList b = a;
      Random rng(5);
      std::vector<Vec3> v(p.size()), w(p.size());
      for (std::size_t i = 0; i < p.size(); ++i) {
        v[i] = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)) * 1e-2;
        w[i] = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)) * 10.0;
      }
      const SpringRates rates{v, w, 4e-7};
      std::size_t opened_some = 0, slid = 0;
      for (int call = 0; call < 20; ++call) {
        ForceField fa, fb;
        compute_forces(p, law, a, fa, &rates);
        dem_forces(p, law, b, fb, &rates);
        double fmax = 0.0, tmax = 0.0;
        for (std::size_t i = 0; i < p.size(); ++i) {
          fmax = std::max(fmax, fa.force[i].norm());
          tmax = std::max(tmax, fa.torque[i].norm());
        }
        double df = 0.0, dtq = 0.0, dxi = 0.0, ximax = 0.0;
        for (std::size_t i = 0; i < p.size(); ++i) {
          df = std::max(df, (fa.force[i] - fb.force[i]).norm());
          dtq = std::max(dtq, (fa.torque[i] - fb.torque[i]).norm());
        }
        for (std::size_t c = 0; c < a.size(); ++c) {
          dxi = std::max(dxi, (a.xi[c] - b.xi[c]).norm());
          ximax = std::max(ximax, a.xi[c].norm());
          REQUIRE(a.touching[c] == b.touching[c]);
        }
        INFO("model " << to_string(model) << " tangential " << tangential << " call " << call);
        REQUIRE(fmax > 0.0);
        CHECK(df <= 1e-12 * fmax);
        CHECK(dtq <= 1e-12 * std::max(tmax, 1e-300));
        CHECK(dxi <= 1e-12 * std::max(ximax, 1e-300));
        CHECK(fb.energy == Approx(fa.energy).epsilon(1e-12));
        CHECK(fb.contacts == fa.contacts);
        CHECK(fb.sliding == fa.sliding);
        CHECK(fb.normal_force_sum == Approx(fa.normal_force_sum).epsilon(1e-12));
        opened_some = std::max(opened_some, a.size() - fa.contacts);
        slid += fa.sliding;
        // move the particles a little so that the springs develop
        for (std::size_t i = 0; i < p.size(); ++i)
          if (!p.fixed[i]) p.u[i] += v[i] * 4e-7;
      }
      CHECK(opened_some > 0);               // the comparison covered open pairs
      if (tangential) CHECK(slid > 0);      // and sliding contacts
    }
}

TEST_CASE("integrator with the specialised loop follows the reference loop", "[unit][dem]") {
  // Polydisperse, not in equilibrium (contacts open and close), frictional
  // with sliding: 300 steps with each force loop, states compared.
  Packing p = disordered(17, 6);
  ContactLaw law;
  law.tangential = true;
  law.mu = 0.1;
  const double dt = 2e-7;
  Dem fast(p, law, dt, 0.05e-3, false), ref(p, law, dt, 0.05e-3, true);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i] && p.layer[i] == 1) {
      fast.set_velocity(i, Vec3(0.01, 0, 0.02));
      ref.set_velocity(i, Vec3(0.01, 0, 0.02));
    }
  for (int s = 0; s < 300; ++s) {
    fast.advance(dt, s % 10 == 0);
    ref.advance(dt, s % 10 == 0);
  }
  double du = 0, umax = 0, dw = 0, wmax = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    du = std::max(du, (fast.displacement(i) - ref.displacement(i)).norm());
    umax = std::max(umax, ref.displacement(i).norm());
    dw = std::max(dw, (fast.angular_velocity(i) - ref.angular_velocity(i)).norm());
    wmax = std::max(wmax, ref.angular_velocity(i).norm());
  }
  INFO("max |du| " << du << " of " << umax << " m; max |dw| " << dw << " of " << wmax << " rad/s; opened "
                   << ref.opened() << ", closed " << ref.closed());
  CHECK(ref.opened() + ref.closed() > 0);
  CHECK(fast.opened() == ref.opened());
  CHECK(fast.closed() == ref.closed());
  CHECK(du <= 1e-9 * umax);
  CHECK(dw <= 1e-9 * wmax);
  CHECK(fast.potential_energy() == Approx(ref.potential_energy()).epsilon(1e-9));
  for (int l = 0; l < p.nz + 2; ++l) CHECK(fast.sigma_zz()[l] == Approx(ref.sigma_zz()[l]).epsilon(1e-9).margin(1e-6));
}

TEST_CASE("the AVX-512, AVX2 and generic force loops record the same signals to the bit", "[unit][dem]") {
  // A packing out of equilibrium (contacts open and close every few steps)
  // with the linear and Hertz laws, and bonded contacts: every recorded array
  // but the potential energy (summed in another order) must be identical.
  warn_missing_isas();
  struct Run {
    NormalModel model;
    bool unilateral;
  };
  for (const Run run : {Run{NormalModel::linear, true}, Run{NormalModel::hertz, true}, Run{NormalModel::linear, false}}) {
    const Packing p = disordered(23, 8);
    ContactLaw law;
    law.normal = run.model;
    const std::array<PulseResult, 3> r = run_each_isa([&] { return short_pulse(p, law, run.unilateral); });
    for (int v : {1, 2}) {
      INFO("model " << int(run.model) << ", unilateral " << run.unilateral << ", generic against "
                    << (v == 1 ? "AVX2" : "AVX-512") << ": " << r[v].clapping_contacts << " clapping contacts");
      if (run.unilateral) CHECK(r[v].clapping_contacts > 0);
      check_same_signals_across_isas(r[0], r[v]);
    }
  }
}
