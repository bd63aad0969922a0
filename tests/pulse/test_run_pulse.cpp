// Tests of the pulse route (run_pulse, pulse/run_pulse.hpp) against the
// closed forms of the monodisperse crystal (docs/theory.md section 9), the
// energy balance, the source, the recorder and pulse.h5 (io/pulse_file.hpp).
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

TEST_CASE("a source too strong for lattice dynamics or too short to inject energy is not a result", "[unit][dem][safety]") {
  FccSpec spec;
  spec.nz = 10;
  PulseOptions o;
  o.duration = 2e-4;
  // 1000 m/s moves the source layer by ~1e-2 m within the run, several layer
  // spacings: the run stops as failed with the reason.
  o.source.velocity = 1000.0;
  o.check_stability = true;
  const PulseResult fast = run_pulse(make_fcc(spec), ContactLaw{}, o);
  CHECK_FALSE(fast.completed);
  CHECK(fast.message.find("left their lattice cells") != std::string::npos);
  // The paper's 0.01 m/s on the same column is a result.
  o.source.velocity = 0.01;
  CHECK(run_pulse(make_fcc(spec), ContactLaw{}, o).completed);
  // A tone burst of one 10 MHz cycle (1e-7 s) is shorter than two time steps.
  o.source.kind = SourceKind::tone_burst;
  o.source.frequency = 1e7;
  o.source.cycles = 1.0;
  CHECK_THROWS_WITH(run_pulse(make_fcc(spec), ContactLaw{}, o), Catch::Contains("two time steps"));
}
