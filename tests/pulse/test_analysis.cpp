// Tests of the signal analyses (include/grainwave/pulse/analysis.hpp) on synthetic
// signals with known spectra and dispersion.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "grainwave/fit/gaps.hpp"
#include "grainwave/pulse/analysis.hpp"

using namespace grainwave;

namespace {

constexpr double kPi = std::numbers::pi;

LayerSignal make_signal(std::size_t S, int L, double dt, double h) {
  LayerSignal s;
  s.n_samples = S;
  s.n_layers = L;
  s.interval = dt;
  s.layer_spacing = h;
  s.values.assign(S * L, 0.0);
  return s;
}

std::size_t argmax(const std::vector<double>& a, std::size_t from = 0) {
  std::size_t b = from;
  for (std::size_t i = from; i < a.size(); ++i)
    if (a[i] > a[b]) b = i;
  return b;
}

}  // namespace

TEST_CASE("power spectrum: frequency grid, peak, static value and window", "[unit][signal]") {
  const std::size_t S = 1500;
  const double dt = 1e-6, f = 20e3;  // f = 30 bins of 1/T = 666.7 Hz
  LayerSignal s = make_signal(S, 3, dt, 1e-3);
  s.static_value = {0.0, 5.0, 0.0};
  for (std::size_t i = 0; i < S; ++i) s.values[i * 3 + 1] = 5.0 + std::sin(2 * kPi * f * i * dt);
  const Spectrum sp = power_spectrum(s, 1);
  CHECK(sp.df == Approx(1.0 / 1.5e-3));
  CHECK(sp.frequency.size() == S / 2 + 1);
  CHECK(sp.frequency[argmax(sp.amplitude, 1)] == Approx(f));
  CHECK(sp.power[30] == Approx(sp.amplitude[30] * sp.amplitude[30]));
  // static value removed: the f = 0 coefficient is only the window's leakage of the sine
  CHECK(sp.amplitude[0] < 1e-3 * sp.amplitude[30]);
  TimeTransformOptions raw;
  raw.baseline = Baseline::none;
  CHECK(power_spectrum(s, 1, raw).amplitude[0] > sp.amplitude[30]);  // the pitfall: a huge f = 0 row
  // a frequency between bins leaks far less with the Hann window than without
  for (std::size_t i = 0; i < S; ++i) s.values[i * 3 + 1] = 5.0 + std::sin(2 * kPi * (f + 333.3) * i * dt);
  TimeTransformOptions none;
  none.window = Window::none;
  const Spectrum a = power_spectrum(s, 1), b = power_spectrum(s, 1, none);
  CHECK(a.amplitude[60] / a.amplitude[30] < 1e-3);
  CHECK(b.amplitude[60] / b.amplitude[30] > 1e-2);
  CHECK(highest_frequency(a.frequency, a.amplitude, 1e-2) < f + 5 * a.df);
  CHECK(highest_frequency(b.frequency, b.amplitude, 1e-2) > f + 20 * b.df);
}

TEST_CASE("dispersion map: k grids of the three space transforms", "[unit][signal]") {
  // 200 mobile layers of the paper's packing between two walls (202 in all).
  const double h = (2e-3 - 1e-6) / std::numbers::sqrt2;
  const int L = 202, N = 200;
  const std::size_t S = 600;
  const double dt = 1e-6;
  LayerSignal s = make_signal(S, L, dt, h);
  // A standing mode of the chain between the walls, mode n = 17, at 30 kHz.
  const int n = 17;
  const double f = 30e3;
  for (std::size_t i = 0; i < S; ++i)
    for (int l = 1; l <= N; ++l) s.values[i * L + l] = std::sin(kPi * n * l / (N + 1.0)) * std::cos(2 * kPi * f * i * dt);
  const double Lz = (N + 1) * h;
  DispersionOptions o;
  o.space = SpaceTransform::sine;
  const DispersionMap ds = dispersion_map(s, o);
  CHECK(ds.n_k == std::size_t(N));
  CHECK(ds.dk == Approx(kPi / Lz));
  // the paper's 1/(2 L_z) ~ 1.77 1/m takes L_z = 200 h; the wall distance 201 h gives 1.760
  CHECK(ds.dk / (2 * kPi) == Approx(1.0 / (2 * 201 * h)));
  CHECK(1.0 / (2 * 200 * h) == Approx(1.77).epsilon(0.005));
  const std::size_t mf = std::size_t(std::lround(f / ds.df));
  std::vector<double> col(ds.n_k);
  for (std::size_t q = 0; q < ds.n_k; ++q) col[q] = ds.at(mf, q);
  const std::size_t qs = argmax(col);
  CHECK(ds.wavenumber[qs] == Approx(n * kPi / Lz));
  // exact basis: the other k are zero to round-off
  double off = 0.0;
  for (std::size_t q = 0; q < ds.n_k; ++q)
    if (q != qs) off = std::max(off, col[q]);
  CHECK(off < 1e-10 * col[qs]);

  o.space = SpaceTransform::zero_pad;
  const DispersionMap dz = dispersion_map(s, o);
  CHECK(dz.dk == Approx(kPi / (N * h)));
  CHECK(dz.n_k == std::size_t(N + 1));
  std::vector<double> cz(dz.n_k);
  for (std::size_t q = 0; q < dz.n_k; ++q) cz[q] = dz.at(mf, q);
  CHECK(std::abs(dz.wavenumber[argmax(cz)] - n * kPi / Lz) <= dz.dk);

  o.space = SpaceTransform::fft;
  const DispersionMap df = dispersion_map(s, o);
  CHECK(df.dk == Approx(2 * kPi / (N * h)));
  CHECK(df.n_k == std::size_t(N / 2 + 1));
}

TEST_CASE("mean wavenumber, gaps and wave speed of a known dispersion", "[unit][signal]") {
  // Travelling waves with w = V k below 12 kHz and none between 12 and 15 kHz
  // (a gap), then again up to 20 kHz; signal(l, t) = sum cos(k_j l h - w_j t).
  const double h = 1.4e-3, V = 200.0, dt = 1e-6;
  const int L = 202;
  const std::size_t S = 1500;
  LayerSignal s = make_signal(S, L, dt, h);
  const double df = 1.0 / (S * dt);
  for (int j = 1; j * df <= 20e3; ++j) {
    const double f = j * df;
    if (f > 12e3 && f < 15e3) continue;
    const double w = 2 * kPi * f, k = w / V;
    for (std::size_t i = 0; i < S; ++i)
      for (int l = 1; l <= 200; ++l) s.values[i * L + l] += std::cos(k * l * h - w * i * dt);
  }
  DispersionOptions o;
  o.space = SpaceTransform::zero_pad;
  const DispersionMap dm = dispersion_map(s, o);
  const MeanWavenumber mk = mean_wavenumber(dm);
  CHECK(mk.cutoff > 0.0);
  const WaveSpeedFit sf = wave_speed(mk, 2e3, 8e3);
  CHECK(sf.points >= 9);
  CHECK(sf.speed == Approx(V).epsilon(0.01));
  CHECK(sf.r2 > 0.99);
  // gap: no coefficient above the cut-off in the middle of 12-15 kHz
  const std::size_t mg = std::size_t(std::lround(13.5e3 / df));
  CHECK(std::isnan(mk.k_mean[mg]));
  CHECK(mk.count[mg] == 0);
  CHECK_FALSE(std::isnan(mk.k_mean[std::size_t(std::lround(10e3 / df))]));
  // the summary's gaps (fit/gaps.hpp): one of them covers 13.5 kHz, none 10 kHz
  const std::vector<fit::Interval> gaps = fit::cutoff_gaps(mk.frequency, mk.k_mean, 20e3);
  int covers = 0;
  for (const fit::Interval& g : gaps) {
    CHECK_FALSE((g.lo_hz <= 10e3 && 10e3 <= g.hi_hz));
    if (g.lo_hz <= 13.5e3 && 13.5e3 <= g.hi_hz) ++covers;
  }
  CHECK(covers == 1);
  // the cut-off depends on the frequency range of the mean (stated choice)
  MeanWavenumberOptions band;
  band.mean_f_max = 25e3;
  CHECK(mean_wavenumber(dm, band).cutoff > mk.cutoff);
}

TEST_CASE("sine fit recovers w0 and h", "[unit][signal]") {
  const double w0 = 2 * kPi * 49.18e3, h = 1.4135e-3;
  std::vector<double> k, w;
  for (int n = 1; n <= 200; ++n) {
    const double kk = n * kPi / (201 * h);
    k.push_back(kk);
    w.push_back(w0 * std::abs(std::sin(h * kk / 2)) * (1.0 + 1e-3 * std::sin(7.0 * n)));  // 0.1 % ripple
  }
  const SineDispersionFit fit = fit_sine(k, w, 1.3e-3);
  CHECK(fit.converged);
  CHECK(fit.omega0 == Approx(w0).epsilon(1e-3));
  CHECK(fit.h == Approx(h).epsilon(1e-3));
  CHECK(fit.residual < 1e-3);
  CHECK(fit.residual > 1e-4);
  CHECK(fit.speed() == Approx(w0 * h / 2).epsilon(2e-3));
}

TEST_CASE("transmission: decay rate of an evanescent frequency", "[unit][signal]") {
  const int L = 52;
  const std::size_t S = 1000;
  const double dt = 1e-6, f = 30e3, alpha = 0.2;
  LayerSignal s = make_signal(S, L, dt, 1e-3);
  for (std::size_t i = 0; i < S; ++i)
    for (int l = 1; l <= 50; ++l) s.values[i * L + l] = std::exp(-alpha * l) * std::sin(2 * kPi * f * i * dt);
  const FrequencyMap fm = frequency_map(s);
  const Transmission t = transmission(fm, 1, 1, 50);
  const std::size_t m = std::size_t(std::lround(f / fm.df));
  CHECK(t.decay_per_layer[m] == Approx(alpha).epsilon(1e-9));
  CHECK(t.ratio[m * L + 11] == Approx(std::exp(-alpha * 10)).epsilon(1e-9));
}

TEST_CASE("the time transform of all layers gives each layer's spectrum: the one-layer transform to the bit",
          "[unit][signal]") {
  // An odd sample count (FFTW's generic sizes) and layers with different
  // static values, so that each layer's baseline matters.
  const std::size_t S = 1501;
  const int L = 7;
  LayerSignal s = make_signal(S, L, 1e-6, 1e-3);
  for (int l = 0; l < L; ++l) s.static_value.push_back(0.1 * l);
  for (std::size_t i = 0; i < S; ++i)
    for (int l = 0; l < L; ++l)
      s.values[i * L + l] = 0.1 * l + std::sin(2 * kPi * 7e3 * i * 1e-6 - 0.4 * l) + 0.01 * std::cos(0.37 * i * l);
  const TimeTransform x = time_transform(s);
  REQUIRE(x.X.size() == (S / 2 + 1) * std::size_t(L));
  for (int l : {0, 3, 6}) {
    const Spectrum a = power_spectrum(s, l), b = power_spectrum(x, l);
    CHECK(a.amplitude == b.amplitude);  // the column of the transform is the one-layer transform, to the bit
    CHECK(a.power == b.power);
  }
  CHECK_THROWS_AS(power_spectrum(x, L), std::invalid_argument);
}
