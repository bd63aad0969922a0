// Tests of the DEM integrator (pulse/integrator.hpp): order of the Verlet
// steps, exact sampling times of run_pulse (pulse/run_pulse.hpp), the
// stability bound (pulse/stability.hpp), Verlet-list rebuilds and progress.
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

TEST_CASE("velocity Verlet is second order: two-particle linear collision", "[physics][dem]") {
  // Relative coordinate: delta(t) = (v/w) sin(w t), w = sqrt(2k/m), while in contact (t < tc = pi/w).
  const ContactLaw law;
  const Packing p = two_spheres();
  const double m = p.mass[0], v = 0.01, w = std::sqrt(2.0 * law.k / m), tc = kPi / w;
  const int checks = 8;  // compare at t = j tc/10, j = 1..8 (in contact)
  std::vector<double> err;
  for (int div : {50, 100, 200, 400}) {
    const double dt = tc / div;
    Dem dem(p, law, dt, 0.05e-3);
    dem.set_velocity(0, Vec3(0, 0, v / 2));
    dem.set_velocity(1, Vec3(0, 0, -v / 2));
    double e = 0.0;
    for (int j = 1; j <= checks; ++j) {
      const double t = j * tc / 10.0;
      for (int s = 0; s < div / 10; ++s) dem.advance(dt);
      REQUIRE(dem.time() == Approx(t).epsilon(1e-12));
      const double delta = 2 * p.radius[0] - (p.ref[1].z() + dem.displacement(1).z() - p.ref[0].z() - dem.displacement(0).z());
      const double vrel = dem.velocity(0).z() - dem.velocity(1).z();
      e = std::max(e, std::abs(delta - v / w * std::sin(w * t)) / (v / w));
      e = std::max(e, std::abs(vrel - v * std::cos(w * t)) / v);
    }
    err.push_back(e);
  }
  for (std::size_t i = 0; i + 1 < err.size(); ++i) {
    const double ratio = err[i] / err[i + 1];
    INFO("dt = tc/" << (50 << i) << ": max error " << err[i] << ", ratio to dt/2: " << ratio);
    CHECK(ratio == Approx(4.0).epsilon(0.05));
  }
  CHECK(err[0] < 2e-3);  // (w dt)^2 / 24 scale at dt = tc/50
}

TEST_CASE("samples are taken at exact times when dt does not divide the interval", "[unit][dem]") {
  // One mobile layer between the two walls: a harmonic oscillator in z with
  // K = 4 (k - f_n/r) per particle, u(t) = (v/w1) sin(w1 t).
  const Packing p = harmonic_layer();
  const ContactLaw law;
  const double w1 = harmonic_layer_omega();
  for (Sampling sampling : {Sampling::interpolate, Sampling::split}) {
    PulseOptions o;
    o.duration = 6e-5;
    o.record_interval = 1e-6;
    o.dt = 2.03e-5 / 50 * 1.013;  // ~0.41 us: no integer number of steps per interval
    o.sampling = sampling;
    REQUIRE(std::abs(std::remainder(o.record_interval, o.dt)) > 0.1 * o.dt);
    const PulseResult r = run_pulse(p, law, o);
    REQUIRE(r.completed);
    REQUIRE(r.n_samples == 61);
    const double A = o.source.velocity / w1;
    double err = 0.0, err_grid = 0.0;
    for (std::size_t s = 0; s < r.n_samples; ++s) {
      CHECK(r.time[s] == double(s) * o.record_interval);
      const double t = r.time[s];
      err = std::max(err, std::abs(r.at(r.u_z, s, 1) - A * std::sin(w1 * t)) / A);
      // what a recorder that takes the nearest grid step would have compared with
      const double tg = std::round(t / o.dt) * o.dt;
      err_grid = std::max(err_grid, std::abs(r.at(r.u_z, s, 1) - A * std::sin(w1 * tg)) / A);
    }
    INFO((sampling == Sampling::split ? "split" : "interpolate") << ": max relative error at exact times " << err
                                                                 << ", against grid times " << err_grid);
    // Verlet's error for a harmonic oscillator started with a velocity: amplitude
    // (w dt)^2/8 plus phase (w dt)^2/24 x w t (5.4e-3 of A at t = 60 us).
    const double wdt = w1 * o.dt;
    CHECK(err < wdt * wdt / 8 + wdt * wdt / 24 * w1 * o.duration);
    CHECK(err_grid > 5 * err);
    const long grid_steps = long(std::ceil(o.duration / o.dt - 1e-9));
    if (sampling == Sampling::split) {
      // every sample but t = 0 needed a split step except those falling on the grid
      CHECK(r.steps == grid_steps);
      CHECK(r.force_evaluations > r.steps);
    } else {
      // regular steps only, up to 3 past T for the last interpolation stencils
      CHECK(r.force_evaluations == r.steps);
      CHECK(r.steps >= grid_steps);
      CHECK(r.steps <= grid_steps + 3);
    }
  }
}

TEST_CASE("interpolated samples follow the closed-form Verlet trajectory of a harmonic layer", "[unit][dem]") {
  // The same oscillator.  Velocity Verlet with a constant step, u_0 = 0 and
  // v_0 = v, gives exactly u_n = v dt sin(n theta) / sin(theta) with
  // cos(theta) = 1 - (w1 dt)^2 / 2: the regular-grid trajectory, defined at
  // every t by t = n dt.  The interpolated samples must follow it to far below
  // the integrator's own error (bound 2e-2 (w dt)^6 = 1e-8 here, pulse/run_pulse.hpp); the
  // split-step samples follow a different trajectory.  Small v, so that the
  // geometric nonlinearity (u/r ~ 2.5e-8) stays out of the comparison.
  const Packing p = harmonic_layer();
  const ContactLaw law;
  const double w1 = harmonic_layer_omega();
  double err_interp = 0.0, err_split = 0.0, err_exact = 0.0;
  for (Sampling sampling : {Sampling::interpolate, Sampling::split}) {
    PulseOptions o;
    o.source.velocity = 1e-5;
    o.duration = 6e-5;
    o.dt = 2.03e-5 / 50 * 1.013;
    o.sampling = sampling;
    const PulseResult r = run_pulse(p, law, o);
    REQUIRE(r.completed);
    const double theta = std::acos(1.0 - 0.5 * (w1 * o.dt) * (w1 * o.dt));
    const double Av = o.source.velocity * o.dt / std::sin(theta), A = o.source.velocity / w1;
    double err = 0.0, errv = 0.0;
    for (std::size_t s = 0; s < r.n_samples; ++s) {
      const double t = r.time[s];
      err = std::max(err, std::abs(r.at(r.u_z, s, 1) - Av * std::sin(theta * t / o.dt)) / A);
      if (sampling == Sampling::interpolate)
        errv = std::max(errv, std::abs(r.at(r.u_z, s, 1) - A * std::sin(w1 * t)) / A);
    }
    (sampling == Sampling::interpolate ? err_interp : err_split) = err;
    if (sampling == Sampling::interpolate) err_exact = errv;
  }
  std::printf("harmonic layer, dt = %.3g s: max |u_z - Verlet closed form| / A = %.2e (interpolated), "
              "%.2e (split steps); interpolated against the exact solution: %.2e\n",
              2.03e-5 / 50 * 1.013, err_interp, err_split, err_exact);
  CHECK(err_interp < 1e-7);
  CHECK(err_split > 100 * err_interp);
  CHECK(err_exact > 100 * err_interp);  // the integrator's own error dominates
}

TEST_CASE("a dt beyond the stability limit is refused; the estimate bounds the true w_max", "[unit][dem]") {
  for (bool tangential : {false, true}) {
    ContactLaw law;
    law.tangential = tangential;
    // A relaxed polydisperse packing (frictionless relaxation; with zero
    // springs it is also an equilibrium of the frictional law).
    Packing p = disordered(3, 4);
    p.u.assign(p.size(), Vec3::Zero());
    ContactList cl(0.05e-3);
    cl.build(p);
    REQUIRE(relax(p, ContactLaw{}, cl, {}).converged);
    cl.build(p);
    ForceField ff;
    compute_forces(p, law, cl, ff);
    const DofMap dofs = make_dof_map(p, tangential);
    const Eigen::MatrixXd K = Eigen::MatrixXd(assemble_stiffness(p, law, cl, dofs, true));
    const Eigen::VectorXd M = mass_diagonal(p, dofs);
    const Eigen::VectorXd s = M.cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd D = s.asDiagonal() * K * s.asDiagonal();
    const double w_true = std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(D, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff());
    const double w_est = omega_max_estimate(p, law, cl);
    INFO("tangential " << tangential << ": w_true " << w_true << " rad/s, estimate " << w_est);
    CHECK(w_est >= w_true);
    CHECK(w_est < 3.0 * w_true);  // a useful bound, not a wild one

    PulseOptions o;
    o.duration = 4e-4;
    o.record_interval = 2e-5;  // longer than dt, so the recorder does not split (shorten) every step
    o.dt = 2.1 / w_true;  // truly unstable
    bool refused = false;
    try {
      run_pulse(p, law, o);
    } catch (const std::invalid_argument& e) {
      refused = std::string(e.what()).find("stability limit") != std::string::npos;
    }
    CHECK(refused);
    // Forced past the check, the same dt blows up: detected, stopped, samples kept.
    o.check_stability = false;
    const PulseResult bad = run_pulse(p, law, o);
    CHECK_FALSE(bad.completed);
    CHECK(bad.message.find("blow-up") != std::string::npos);
    CHECK(bad.n_samples > 0);
    CHECK(bad.n_samples < 21);
    // Below the limit: runs and conserves energy.
    o.check_stability = true;
    o.dt = 0.5 * o.stability_margin * 2.0 / w_est;
    const PulseResult good = run_pulse(p, law, o);
    CHECK(good.completed);
    // (w dt / 2)^2: Verlet's energy fluctuation of the highest mode
    CHECK(good.max_energy_error < std::pow(w_true * o.dt / 2, 2));
  }
}

TEST_CASE("Verlet list rebuilds: a pair enters the list, collides and separates", "[unit][dem]") {
  // Two spheres 3 um apart approach at 0.01 m/s; skin 1 um, so the pair is
  // not in the first list and is found by a rebuild.  The linear collision is
  // elastic: the relative velocity reverses.  One closing, one opening.
  Packing p = two_spheres();
  p.ref[1].z() += 3e-6;
  const ContactLaw law;
  const double v = 0.01, w = std::sqrt(2.0 * law.k / p.mass[0]), tc = kPi / w, dt = tc / 100;
  Dem dem(p, law, dt, 1e-6);
  dem.set_velocity(0, Vec3(0, 0, v / 2));
  dem.set_velocity(1, Vec3(0, 0, -v / 2));
  REQUIRE(dem.touching() == 0);
  dem.run_to(3e-6 / v + 1.5 * tc);
  CHECK(dem.rebuilds() >= 1);
  CHECK(dem.closed() == 1);
  CHECK(dem.opened() == 1);
  CHECK(dem.clapping_contacts() == 1);
  CHECK(dem.touching() == 0);
  const double vrel = dem.velocity(1).z() - dem.velocity(0).z();
  CHECK(vrel == Approx(v).epsilon(1e-3));  // restitution 1 to O(dt^2)
}

TEST_CASE("progress callback: at most ~50 calls, increasing, the last at T", "[unit][dem]") {
  FccSpec spec;
  spec.nz = 20;
  const Packing p = make_fcc(spec);
  for (bool record : {true, false}) {
    PulseOptions o;
    o.duration = 2e-4;
    o.record = record;
    std::vector<double> done;
    o.progress = [&](double t, double total) {
      CHECK(total == o.duration);
      done.push_back(t);
    };
    const PulseResult r = run_pulse(p, ContactLaw{}, o);
    REQUIRE(r.completed);
    INFO("record " << record << ", " << done.size() << " calls");
    REQUIRE(done.size() >= 10);
    CHECK(done.size() <= 52);
    for (std::size_t k = 1; k < done.size(); ++k) CHECK(done[k] > done[k - 1]);
    CHECK(done.back() == o.duration);
    CHECK(done.front() >= 0.0);
  }
  PulseOptions o;  // empty: never called, nothing breaks
  o.duration = 1e-5;
  CHECK(run_pulse(p, ContactLaw{}, o).completed);
}
