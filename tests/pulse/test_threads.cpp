// Tests of the threaded force loops and of the two-pass frictional loop
// (src/pulse/forces, docs/theory.md section 11): the recorded signals are the
// same bits for any thread count and instruction set, the frictional loop
// follows compute_forces (the reference loop), and its Coulomb cap holds in a
// sliding contact.
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <vector>

#include "grainwave/contact/list.hpp"
#include "grainwave/pulse/integrator.hpp"
#include "grainwave/pulse/run_pulse.hpp"
#include "grainwave/util/simd.hpp"
#include "grainwave/util/threads.hpp"
#include "support/fixtures.hpp"

using namespace grainwave;
using namespace grainwave::test;

namespace {

// A packing out of equilibrium (contacts open and close every few steps),
// 4 x 4 x 48 (800 particles: 13 blocks of 64, so 4 parallel chunks of
// blocks in each pass, more than 3 threads), recorded for 1e-4 s
// (short_pulse).
PulseResult short_run(const ContactLaw& law, bool unilateral = true) {
  return short_pulse(disordered(29, 48), law, unilateral);
}

void require_same_bits(const PulseResult& a, const PulseResult& b) {
  check_same_layer_signals(a, b);
  CHECK(a.potential == b.potential);
  CHECK(a.source_work == b.source_work);
}

ContactLaw sliding_friction() {
  ContactLaw law = frictional();
  law.mu = 0.1;  // small, so that contacts slide
  return law;
}

}  // namespace

TEST_CASE("pulse signals are the same bits with 1 2 and 3 threads (frictionless and frictional)", "[unit][pulse]") {
  const int before = threads();
  for (const ContactLaw& law : {ContactLaw{}, sliding_friction()}) {
    PulseResult r[3];
    for (int t = 1; t <= 3; ++t) {
      set_threads(t);
      r[t - 1] = short_run(law);
    }
    set_threads(before);
    for (int t = 2; t <= 3; ++t) {
      INFO("tangential " << law.tangential << ": 1 thread against " << t << "; " << r[0].clapping_contacts
                         << " clapping contacts");
      CHECK(r[0].clapping_contacts > 0);  // the flag updates ran too
      require_same_bits(r[0], r[t - 1]);
    }
  }
}

TEST_CASE("pulse signals are the same bits with 1 2 and 3 threads when the pairs span many blocks", "[unit][pulse]") {
  // The particles of short_run's packing in a shuffled order: pairs join
  // particles many blocks apart (lag ~ the number of blocks), so a thread's
  // pass 2 reads the pass 1 of blocks far outside its own range
  // (forces/blocks.hpp), and the layer sums take the unsorted path.
  const Packing sorted = disordered(29, 48);
  std::vector<std::size_t> order(sorted.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  Random rng(5);
  for (std::size_t i = order.size() - 1; i > 0; --i)
    std::swap(order[i], order[std::size_t(rng.uniform(0.0, double(i + 1))) % (i + 1)]);
  Packing p = sorted;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::size_t i = order[k];
    p.ref[k] = sorted.ref[i]; p.u[k] = sorted.u[i]; p.radius[k] = sorted.radius[i];
    p.mass[k] = sorted.mass[i]; p.inertia[k] = sorted.inertia[i];
    p.fixed[k] = sorted.fixed[i]; p.layer[k] = sorted.layer[i];
  }
  const int before = threads();
  for (const ContactLaw& law : {ContactLaw{}, sliding_friction()}) {
    PulseResult r[3];
    for (int t = 1; t <= 3; ++t) {
      set_threads(t);
      r[t - 1] = short_pulse(p, law);
    }
    set_threads(before);
    for (int t = 2; t <= 3; ++t) {
      INFO("tangential " << law.tangential << ", shuffled: 1 thread against " << t);
      CHECK(r[0].clapping_contacts > 0);
      require_same_bits(r[0], r[t - 1]);
    }
  }
}

TEST_CASE("the frictional loop in AVX-512 AVX2 and generic versions records the same signals to the bit", "[unit][pulse]") {
  // linear, Hertz and bonded contacts with sliding springs: every recorded
  // array but the potential energy (summed per block in lanes of each width)
  warn_missing_isas();
  for (int run = 0; run < 3; ++run) {
    ContactLaw law = sliding_friction();
    if (run == 1) law.normal = NormalModel::hertz;
    const std::array<PulseResult, 3> r = run_each_isa([&] { return short_run(law, run != 2); });
    for (int v : {1, 2}) {
      INFO("run " << run << " (linear, Hertz, bonded), generic against " << (v == 1 ? "AVX2" : "AVX-512"));
      check_same_signals_across_isas(r[0], r[v]);
    }
  }
}

TEST_CASE("the two-pass frictional loop follows the reference loop (forces torques springs)", "[unit][pulse]") {
  // Polydisperse, out of equilibrium, sliding springs (mu = 0.1), initial
  // velocities and spins: Dem with its own loop and Dem on compute_forces,
  // compared after 1, 10 and 100 steps.  Both evaluate the same inline
  // ContactLaw kernels on the same separations, so the first evaluation
  // agrees to the last bits of the per particle sums (observed 3e-16 of the
  // largest value; required 1e-13); afterwards the trajectories separate by
  // round-off amplified by the contacts that open, close and slide (observed
  // 8e-16 after 10 steps, 1.1e-13 after 100): 1e-9 of the largest value, as
  // in test_forces.cpp, leaves room for that growth and is still far below
  // any physical difference (a wrong sign, lever arm or cap changes these by
  // O(1)).
  const Packing p = disordered(31, 8);
  const ContactLaw law = sliding_friction();
  const double dt = 2e-7;
  Dem fast(p, law, dt, 0.05e-3, false), ref(p, law, dt, 0.05e-3, true);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i]) {
      const Vec3 v(0.01 * std::sin(0.7 * double(i)), 0.01 * std::cos(1.3 * double(i)), 0.02 * std::sin(2.1 * double(i)));
      fast.set_velocity(i, v);
      ref.set_velocity(i, v);
    }
  int steps = 0;
  for (int target : {1, 10, 100}) {
    for (; steps < target; ++steps) {
      fast.advance(dt, true);
      ref.advance(dt, true);
    }
    double df = 0, fmax = 0, dt_ = 0, tmax = 0, dxi = 0, ximax = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      df = std::max(df, (fast.force(i) - ref.force(i)).norm());
      fmax = std::max(fmax, ref.force(i).norm());
      dt_ = std::max(dt_, (fast.torque(i) - ref.torque(i)).norm());
      tmax = std::max(tmax, ref.torque(i).norm());
    }
    ContactList a(0.05e-3), b(0.05e-3);
    fast.packing(&a);
    ref.packing(&b);
    REQUIRE(a.size() == b.size());
    for (std::size_t c = 0; c < a.size(); ++c) {
      dxi = std::max(dxi, (a.xi[c] - b.xi[c]).norm());
      ximax = std::max(ximax, b.xi[c].norm());
    }
    const double tol = steps == 1 ? 1e-13 : 1e-9;
    INFO("after " << steps << " steps: |dF| " << df << " of " << fmax << " N, |dT| " << dt_ << " of " << tmax
                  << " N m, |dxi| " << dxi << " of " << ximax << " m");
    REQUIRE(tmax > 0.0);
    REQUIRE(ximax > 0.0);
    CHECK(df <= tol * fmax);
    CHECK(dt_ <= tol * tmax);
    CHECK(dxi <= tol * ximax);
    CHECK(fast.opened() == ref.opened());
    CHECK(fast.closed() == ref.closed());
    CHECK(fast.potential_energy() == Approx(ref.potential_energy()).epsilon(tol));
    for (int l = 0; l < p.nz + 2; ++l)
      CHECK(fast.sigma_zz()[l] == Approx(ref.sigma_zz()[l]).epsilon(tol).margin(1e-6));
  }
  CHECK(fast.opened() + fast.closed() > 0);
}

TEST_CASE("a sliding contact in the DEM loop: k_t xi grows as k_t v t then stays at mu f_n", "[unit][pulse]") {
  // Particle 0 fixed and driven along -x at v; particle 1 mobile but so heavy
  // (mass and inertia x 1e11) that it stays put and does not spin: the
  // contact point slides at v along x.  The spring sticks, f_t = k_t v t
  // (against the motion), until k_t |xi| reaches mu f_n at t = mu f_n /
  // (k_t v); from then on |f_t| = mu f_n exactly (the cap), f_n = k delta.
  const double a = 1e-3, delta = 1e-6, v = 0.01;
  Packing p = pair_packing(Vec3(0, 0, 2 * a - delta));
  p.fixed = {1, 0};
  p.mass[1] *= 1e11;
  p.inertia[1] *= 1e11;
  ContactLaw law = frictional();
  law.mu = 0.5;
  const double dt = 1e-7, t_slide = law.mu * law.k * delta / (law.k_t * v);
  Dem dem(p, law, dt, 1e-5);
  dem.drive({0}, [v](double t) { return Vec3(-v * t, 0, 0); });
  int sticking = 0, capped = 0;
  while (dem.time() < 2.0 * t_slide) {
    dem.advance(dt, true);
    const Vec3 r = (p.ref[1] + dem.displacement(1)) - (p.ref[0] + dem.displacement(0));
    const Vec3 n = r.normalized();
    const double f_n = law.k * (2 * a - r.norm());
    const Vec3 f = dem.force(1);
    const Vec3 f_t = f - n * n.dot(f);
    INFO("t = " << dem.time() << " s: f_n " << f_n << " N, |f_t| " << f_t.norm() << " N");
    REQUIRE(f_n > 0.0);
    CHECK(f.dot(n) == Approx(f_n).epsilon(1e-9));
    CHECK(f_t.x() < 0.0);  // against the sliding of 1 relative to 0 (+x)
    if (dem.time() < 0.99 * t_slide) {
      CHECK(f_t.norm() == Approx(law.k_t * v * dem.time()).epsilon(1e-3));
      ++sticking;
    } else if (dem.time() > 1.01 * t_slide) {
      CHECK(f_t.norm() == Approx(law.mu * f_n).epsilon(1e-9));
      ++capped;
    }
  }
  CHECK(sticking > 100);
  CHECK(capped > 100);
}
