// Tests of the DEM integrator, source and recorder (include/grainwave/dem.hpp)
// and, through them, of the pulse route against the closed forms of the
// monodisperse crystal (PHYSICS.md section 4).
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <unistd.h>

#include "grainwave/pulse/integrator.hpp"
#include "grainwave/util/simd.hpp"
#include "grainwave/contact/stiffness.hpp"
#include "grainwave/io/h5.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"
#include "grainwave/pulse/analysis.hpp"

using namespace grainwave;

namespace {

constexpr double kPi = std::numbers::pi;

// Closed forms of the monodisperse crystal with the paper's parameters.
struct Crystal {
  double a = 1e-3, rho = 2000.0, delta = 1e-6, k = 1e5;
  double m() const { return 4.0 / 3.0 * kPi * a * a * a * rho; }
  double r() const { return 2 * a - delta; }
  double h() const { return r() / std::numbers::sqrt2; }
  double fr() const { return k * delta / r(); }  // f_n / r = 50.03 N/m
  double w0_p() const { return 2.0 * std::sqrt(2.0 * (k - fr()) / m()); }
  double w0_s() const { return 2.0 * std::sqrt((k - 3.0 * fr()) / m()); }
};

// Two spheres on the z axis, touching (delta = 0), approaching at relative speed v.
Packing two_spheres(double v_unused = 0.0) {
  (void)v_unused;
  Packing p;
  p.box.lx = p.box.ly = 0.1;
  p.density = 2000.0;
  const double a = 1e-3;
  p.ref = {Vec3(0.05, 0.05, 0.01), Vec3(0.05, 0.05, 0.01 + 2 * a)};
  p.u.assign(2, Vec3::Zero());
  p.radius = {a, a};
  p.fixed = {0, 0};
  p.layer = {1, 2};
  p.nz = 2;
  p.layer_spacing = 2 * a;
  p.update_masses();
  return p;
}

// Small disordered packing: radii spread, random displacements (some contacts
// open), used to compare force loops.
// One mobile layer between the two walls: a harmonic oscillator in z with
// K = 4 (k - f_n/r) per particle, angular frequency harmonic_layer_omega().
Packing harmonic_layer() {
  FccSpec spec;
  spec.nz = 1;
  return make_fcc(spec);
}
double harmonic_layer_omega() {
  const Crystal c;
  return std::sqrt(4.0 * (c.k - c.fr()) / c.m());
}

Packing disordered(std::uint64_t seed, int nz = 6) {
  FccSpec spec;
  spec.nz = nz;
  Packing p = make_fcc(spec);
  randomise_radii(p, 2e-6, seed);
  Random rng(seed + 7);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i]) p.u[i] = Vec3(rng.uniform(-3e-7, 3e-7), rng.uniform(-3e-7, 3e-7), rng.uniform(-3e-7, 3e-7));
  return p;
}

PulseResult paper_run(Polarisation pol, NormalModel model = NormalModel::linear) {
  Packing p = make_fcc({});
  ContactLaw law;
  law.normal = model;
  PulseOptions o;
  o.source.polarisation = pol;
  return run_pulse(p, law, o);
}

const PulseResult& mono_p() {
  static const PulseResult r = paper_run(Polarisation::P);
  return r;
}
const PulseResult& mono_s() {
  static const PulseResult r = paper_run(Polarisation::S);
  return r;
}

}  // namespace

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

TEST_CASE("energy is conserved over the paper's run (monodisperse P pulse, dt = tc/50)", "[physics][dem]") {
  const PulseResult& r = mono_p();
  const Crystal c;
  REQUIRE(r.completed);
  REQUIRE(r.n_samples == 1501);
  // Velocity Verlet conserves a shadow energy; for a harmonic mode of angular
  // frequency w the true energy oscillates by at most (w dt / 2)^2 of the mode
  // energy.  The highest mode excited is w0_P, so the bound is (w0 dt / 2)^2
  // (3.9e-3 here) of the pulse energy, and no drift beyond it.
  const double bound = std::pow(c.w0_p() * r.dt / 2.0, 2);
  INFO("max |E - E0| / E_pulse = " << r.max_energy_error << ", bound " << bound);
  CHECK(r.max_energy_error < bound);
  const double e_pulse = 16 * 0.5 * c.m() * 1e-4;
  CHECK(r.injected_energy == Approx(e_pulse).epsilon(1e-12));
  // Drift: mean error of the last 100 samples vs the first 100.
  auto mean_err = [&](std::size_t s0) {
    double s = 0;
    for (std::size_t i = s0; i < s0 + 100; ++i) s += r.kinetic[i] + r.potential[i];
    return s / 100.0;
  };
  const double drift = std::abs(mean_err(r.n_samples - 100) - mean_err(1)) / e_pulse;
  INFO("drift of the mean energy over the run: " << drift);
  CHECK(drift < bound / 10);
  CHECK(r.clapping_contacts == 0);  // the crystal never opens a contact at this amplitude
  CHECK(r.dt == Approx(r.tc / 50).epsilon(1e-12));
  CHECK(r.tc == Approx(kPi * std::sqrt(c.m() / (2 * c.k))).epsilon(1e-12));
  CHECK(r.tc == Approx(2.03e-5).epsilon(0.005));
}

TEST_CASE("monodisperse P pulse: band edge, sine dispersion and wave speed", "[physics][dem]") {
  const PulseResult& r = mono_p();
  const Crystal c;
  REQUIRE(r.completed);
  const double f0 = c.w0_p() / (2 * kPi), vp = c.w0_p() * c.h() / 2;
  // 49.18 kHz and 218.4 m/s are the values without the f_n/r term, which lowers them by 2.5e-4
  REQUIRE(f0 == Approx(49.18e3 * (1 - 2.5e-4)).epsilon(1e-4));
  REQUIRE(vp == Approx(218.4 * (1 - 2.5e-4)).epsilon(2e-4));

  // Highest transmitted frequency: spectrum of the layer stress, layers 10 .. 190
  // averaged, Hann window, static stress removed; threshold 1 % of the peak.
  const FrequencyMap fm = frequency_map(layer_signal(r, Quantity::sigma_zz));
  std::vector<double> mean(fm.n_freq, 0.0);
  for (std::size_t m = 0; m < fm.n_freq; ++m)
    for (int l = 10; l <= 190; ++l) mean[m] += fm.at(m, l) / 181.0;
  const double fmax = highest_frequency(fm.frequency, mean, 1e-2);
  INFO("highest frequency " << fmax << " Hz, closed form " << f0 << " Hz, bin " << fm.df << " Hz");
  CHECK(std::abs(fmax - f0) <= fm.df);

  // Sine fit to the ridge of the dispersion map of u_z (sine transform: the
  // exact mode basis of the chain between the walls).
  const DispersionMap dm = dispersion_map(layer_signal(r, Quantity::u_z));
  const DispersionPoints pts = dispersion_ridge(dm);
  const SineDispersionFit fit = fit_sine(pts.k, pts.omega, r.layer_spacing);
  INFO("fit: f0 = " << fit.omega0 / (2 * kPi) << " Hz, h = " << fit.h << " m, residual " << fit.residual << ", points "
                    << fit.points << ", V = " << fit.speed());
  CHECK(fit.points > 100);
  CHECK(fit.omega0 == Approx(c.w0_p()).epsilon(5e-3));
  CHECK(fit.speed() == Approx(vp).epsilon(5e-3));
  CHECK(fit.h == Approx(c.h()).epsilon(5e-3));
  CHECK(fit.residual < 5e-3);

  // Slope of the cut-off weighted mean wavenumber, 2-8 kHz, from the stress
  // (the paper's signal), zero-padded FFT over the layers (k step pi / L_z).
  DispersionOptions dopt;
  dopt.space = SpaceTransform::zero_pad;
  const DispersionMap ds = dispersion_map(layer_signal(r, Quantity::sigma_zz), dopt);
  const MeanWavenumber mk = mean_wavenumber(ds);
  const WaveSpeedFit sf = wave_speed(mk, 2e3, 8e3);
  INFO("2-8 kHz slope " << sf.speed << " m/s from " << sf.points << " points, r2 " << sf.r2);
  CHECK(sf.points >= 8);
  CHECK(sf.speed == Approx(vp).epsilon(0.03));
}

TEST_CASE("monodisperse S pulse: band edge 34.78 kHz and V_P / V_S = sqrt(2)", "[physics][dem]") {
  const PulseResult& rs = mono_s();
  const PulseResult& rp = mono_p();
  const Crystal c;
  REQUIRE(rs.completed);
  const double f0 = c.w0_s() / (2 * kPi);
  REQUIRE(f0 == Approx(34.78e3 * (1 - 7.5e-4)).epsilon(1e-4));  // 34.78 kHz is without f_n/r
  const FrequencyMap fm = frequency_map(layer_signal(rs, Quantity::sigma_xz));
  std::vector<double> mean(fm.n_freq, 0.0);
  for (std::size_t m = 0; m < fm.n_freq; ++m)
    for (int l = 10; l <= 190; ++l) mean[m] += fm.at(m, l) / 181.0;
  const double fmax = highest_frequency(fm.frequency, mean, 1e-2);
  INFO("S highest frequency " << fmax << " Hz, closed form " << f0 << " Hz");
  CHECK(std::abs(fmax - f0) <= fm.df);

  const SineDispersionFit fs = [&] {
    const DispersionPoints pts = dispersion_ridge(dispersion_map(layer_signal(rs, Quantity::u_x)));
    return fit_sine(pts.k, pts.omega, rs.layer_spacing);
  }();
  const SineDispersionFit fp = [&] {
    const DispersionPoints pts = dispersion_ridge(dispersion_map(layer_signal(rp, Quantity::u_z)));
    return fit_sine(pts.k, pts.omega, rp.layer_spacing);
  }();
  INFO("V_P = " << fp.speed() << " m/s, V_S = " << fs.speed() << " m/s, S fit f0 = " << fs.omega0 / (2 * kPi));
  CHECK(fs.omega0 == Approx(c.w0_s()).epsilon(5e-3));
  CHECK(fp.speed() / fs.speed() == Approx(std::numbers::sqrt2).epsilon(0.01));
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
  // the integrator's own error (bound 2e-2 (w dt)^6 = 1e-8 here, dem.hpp); the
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

TEST_CASE("tone burst from the bottom wall: energy balance and frequency", "[physics][dem]") {
  FccSpec spec;
  spec.nz = 60;
  const Packing p = make_fcc(spec);
  const ContactLaw law;
  PulseOptions o;
  o.source.kind = SourceKind::tone_burst;
  o.source.frequency = 10e3;
  o.source.cycles = 6;
  o.source.amplitude = 1e-8;
  o.duration = 1.2e-3;
  const PulseResult r = run_pulse(p, law, o);
  REQUIRE(r.completed);
  INFO("energy error " << r.max_energy_error << " of the injected " << r.injected_energy << " J");
  CHECK(r.injected_energy > 0.0);
  CHECK(r.max_energy_error < 1e-2);
  // wall displacement follows the prescription at the sample times
  const double tb = 6 / 10e3, t = 3.1e-4;
  const std::size_t s = std::size_t(std::llround(t / o.record_interval));
  const double w = std::sin(kPi * t / tb);
  CHECK(r.at(r.u_z, s, 0) == Approx(1e-8 * w * w * std::sin(2 * kPi * 10e3 * t)).epsilon(1e-9));
  // spectral peak of layer 30 at the drive frequency (within the burst's width f/cycles)
  const Spectrum sp = power_spectrum(layer_signal(r, Quantity::u_z), 30);
  std::size_t best = 1;
  for (std::size_t m = 1; m < sp.amplitude.size(); ++m)
    if (sp.amplitude[m] > sp.amplitude[best]) best = m;
  CHECK(std::abs(sp.frequency[best] - 10e3) < 10e3 / 6);
}

TEST_CASE("pulse result written to HDF5 with shapes and units", "[unit][dem]") {
  FccSpec spec;
  spec.nz = 8;
  PulseOptions o;
  o.duration = 2e-5;
  const PulseResult r = run_pulse(make_fcc(spec), ContactLaw{}, o);
  REQUIRE(r.completed);
  const std::string path = "/tmp/grainwave_test_pulse_" + std::to_string(::getpid()) + ".h5";
  write_pulse_h5(path, r, {{"case", "unit test"}});
  {
    H5File f = H5File::open(path);
    std::vector<std::size_t> shape;
    const auto szz = f.read_doubles("sigma_zz", &shape);
    REQUIRE(shape.size() == 2);
    CHECK(shape[0] == r.n_samples);
    CHECK(shape[1] == std::size_t(r.n_layers));
    CHECK(std::ranges::equal(szz, r.sigma_zz));
    CHECK(f.unit("sigma_zz") == "Pa");
    CHECK(f.read_scalar("dt") == r.dt);
    CHECK(f.read_string_attribute("case") == "unit test");
    CHECK(f.read_ints("opened") == r.opened);
  }
  std::remove(path.c_str());
}

TEST_CASE("recorded static stress equals analyse_structure's", "[unit][dem]") {
  Packing p = disordered(21, 8);
  p.u.assign(p.size(), Vec3::Zero());
  const ContactLaw law;
  ContactList cl(0.05e-3);
  cl.build(p);
  const Structure st = analyse_structure(p, law, cl);
  PulseOptions o;
  o.duration = 1e-6;
  o.source.velocity = 0.0;
  const PulseResult r = run_pulse(p, law, o);
  REQUIRE(r.sigma_zz_static.size() == st.sigma_zz.size());
  double smax = 0.0;
  for (double v : st.sigma_zz) smax = std::max(smax, std::abs(v));
  for (std::size_t l = 0; l < st.sigma_zz.size(); ++l) {
    CHECK(std::abs(r.sigma_zz_static[l] - st.sigma_zz[l]) <= 1e-12 * smax);
    CHECK(std::abs(r.sigma_xz_static[l] - st.sigma_xz[l]) <= 1e-12 * smax);
  }
  CHECK(st.sigma_zz[0] > 0.0);  // the wall layers' contacts are counted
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
  const Isa best = active_isa();
  if (best != Isa::avx512)
    WARN("this CPU lacks AVX-512" << (best == Isa::generic ? " and AVX2" : "") << ": those loops are not compared");
  struct Run {
    NormalModel model;
    bool unilateral;
  };
  for (const Run run : {Run{NormalModel::linear, true}, Run{NormalModel::hertz, true}, Run{NormalModel::linear, false}}) {
    const Packing p = disordered(23, 8);
    ContactLaw law;
    law.normal = run.model;
    PulseOptions o;
    o.duration = 1e-4;
    o.record_interval = 1e-6;
    o.unilateral = run.unilateral;
    o.check_stability = false;  // the packing is not relaxed: its w_max bound is not the point here
    o.energy_tolerance = 1e9;   // nor its energy balance
    PulseResult r[3];
    for (Isa simd : {Isa::generic, Isa::avx2, Isa::avx512}) {
      const Isa before = set_isa_limit(simd);
      r[int(simd)] = run_pulse(p, law, o);
      set_isa_limit(before);
    }
    for (int v : {1, 2}) {
      INFO("model " << int(run.model) << ", unilateral " << run.unilateral << ", generic against "
                    << (v == 1 ? "AVX2" : "AVX-512") << ": " << r[v].clapping_contacts << " clapping contacts");
      REQUIRE(r[0].n_samples == r[v].n_samples);
      if (run.unilateral) CHECK(r[v].clapping_contacts > 0);
      CHECK(r[0].sigma_zz == r[v].sigma_zz);
      CHECK(r[0].sigma_xz == r[v].sigma_xz);
      CHECK(r[0].u_z == r[v].u_z);
      CHECK(r[0].u_x == r[v].u_x);
      CHECK(r[0].v_z == r[v].v_z);
      CHECK(r[0].v_x == r[v].v_x);
      CHECK(r[0].kinetic == r[v].kinetic);
      CHECK(r[0].opened == r[v].opened);
      CHECK(r[0].closed == r[v].closed);
      for (std::size_t s = 0; s < r[0].n_samples; ++s)
        CHECK(r[0].potential[s] == Approx(r[v].potential[s]).epsilon(1e-13));
    }
  }
}

TEST_CASE("clapping contacts in a relaxed polydisperse packing", "[physics][dem]") {
  // Da = 2 delta_bar, relaxed (linear law).  Invariant: initial + closed - opened = final.
  FccSpec spec;
  spec.nz = 60;
  Packing p = make_fcc(spec);
  randomise_radii(p, 2e-6, 1);
  const ContactLaw law;
  ContactList cl(0.05e-3);
  cl.build(p);
  REQUIRE(relax(p, law, cl, {}).converged);
  std::vector<std::int64_t> clap;
  for (double v : {0.01, 1e-4}) {
    PulseOptions o;
    o.source.velocity = v;
    o.duration = 5e-4;
    const PulseResult r = run_pulse(p, law, o);
    REQUIRE(r.completed);
    std::int64_t op = 0, cls = 0;
    for (std::size_t s = 0; s < r.n_samples; ++s) {
      op += r.opened[s];
      cls += r.closed[s];
    }
    INFO("v = " << v << ": " << r.clapping_contacts << " clapping contacts of " << r.contacts_initial << ", "
                << op << " openings, " << cls << " closings, energy error " << r.max_energy_error);
    CHECK(r.contacts_initial + cls - op == r.contacts_final);
    CHECK(r.max_energy_error < std::pow(Crystal{}.w0_p() * r.dt / 2, 2));
    clap.push_back(r.clapping_contacts);
  }
  CHECK(clap[0] > 0);
  CHECK(clap[1] < clap[0]);  // fewer at 100 times smaller amplitude
}

TEST_CASE("monodisperse P pulse with Hertz contacts: w0 from k_n = 3/2 k_H delta^(1/2)", "[physics][dem]") {
  const PulseResult r = paper_run(Polarisation::P, NormalModel::hertz);
  REQUIRE(r.completed);
  const ContactLaw law{NormalModel::hertz};
  const Crystal c;
  const double kn = 1.5 * law.k_hertz * std::sqrt(c.delta), fr = law.k_hertz * std::pow(c.delta, 1.5) / c.r();
  const double w0 = 2.0 * std::sqrt(2.0 * (kn - fr) / c.m());
  REQUIRE(w0 / (2 * kPi) == Approx(40.4e3).epsilon(1e-3));
  const DispersionPoints pts = dispersion_ridge(dispersion_map(layer_signal(r, Quantity::u_z)));
  const SineDispersionFit fit = fit_sine(pts.k, pts.omega, r.layer_spacing);
  INFO("Hertz fit f0 = " << fit.omega0 / (2 * kPi) << " Hz, V = " << fit.speed() << " m/s");
  CHECK(fit.omega0 == Approx(w0).epsilon(5e-3));
  CHECK(fit.speed() == Approx(w0 * c.h() / 2).epsilon(5e-3));
  CHECK(r.max_energy_error < std::pow(w0 * r.dt / 2, 2));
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

TEST_CASE("monodisperse P pulse with tangential springs: K_eff = 2 (k_n + k_t - f_n/r)", "[physics][dem]") {
  // A P wave along z shears every inter-layer contact (at 45 degrees), so the
  // tangential springs stiffen the chain: f0 = 53.9 kHz, V = 239 m/s.  Plane
  // P waves do not rotate the particles (by symmetry), so no rotational branch.
  Packing p = make_fcc({});
  ContactLaw law;
  law.tangential = true;
  const PulseResult r = run_pulse(p, law, PulseOptions{});
  REQUIRE(r.completed);
  const Crystal c;
  const double w0 = 2.0 * std::sqrt(2.0 * (c.k + law.k_t - c.fr()) / c.m());
  REQUIRE(w0 / (2 * kPi) == Approx(53.9e3).epsilon(1e-3));
  const DispersionPoints pts = dispersion_ridge(dispersion_map(layer_signal(r, Quantity::u_z)));
  const SineDispersionFit fit = fit_sine(pts.k, pts.omega, r.layer_spacing);
  INFO("frictional fit f0 = " << fit.omega0 / (2 * kPi) << " Hz, V = " << fit.speed() << " m/s");
  CHECK(fit.omega0 == Approx(w0).epsilon(5e-3));
  CHECK(fit.speed() == Approx(w0 * c.h() / 2).epsilon(5e-3));
  CHECK(r.max_energy_error < std::pow(w0 * r.dt / 2, 2));
  CHECK(r.clapping_contacts == 0);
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
