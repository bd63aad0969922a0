#include "grainwave/pulse/analysis.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "grainwave/fit/line.hpp"

namespace grainwave {

std::string to_string(Window w) { return w == Window::hann ? "hann" : "none"; }
std::string to_string(Baseline b) {
  switch (b) {
    case Baseline::none: return "none";
    case Baseline::given: return "static";
    case Baseline::first_sample: return "first_sample";
    case Baseline::time_mean: return "time_mean";
  }
  return "?";
}
std::string to_string(Quantity q) {
  switch (q) {
    case Quantity::sigma_zz: return "sigma_zz";
    case Quantity::sigma_xz: return "sigma_xz";
    case Quantity::u_z: return "u_z";
    case Quantity::u_x: return "u_x";
    case Quantity::v_z: return "v_z";
    case Quantity::v_x: return "v_x";
  }
  return "?";
}
std::string to_string(SpaceTransform s) {
  switch (s) {
    case SpaceTransform::fft: return "fft";
    case SpaceTransform::zero_pad: return "zero_pad";
    case SpaceTransform::sine: return "sine";
  }
  return "?";
}
SpaceTransform space_transform_from_string(const std::string& s) {
  if (s == "fft") return SpaceTransform::fft;
  if (s == "zero_pad") return SpaceTransform::zero_pad;
  if (s == "sine") return SpaceTransform::sine;
  throw std::invalid_argument("unknown space transform '" + s + "' (allowed: fft, zero_pad, sine)");
}

LayerSignal layer_signal(const PulseResult& r, Quantity q) {
  LayerSignal s;
  s.n_samples = r.n_samples;
  s.n_layers = r.n_layers;
  s.interval = r.record_interval;
  s.layer_spacing = r.layer_spacing;
  switch (q) {
    case Quantity::sigma_zz: s.values.assign(r.sigma_zz.begin(), r.sigma_zz.end());
      s.static_value.assign(r.sigma_zz_static.begin(), r.sigma_zz_static.end()); break;
    case Quantity::sigma_xz: s.values.assign(r.sigma_xz.begin(), r.sigma_xz.end());
      s.static_value.assign(r.sigma_xz_static.begin(), r.sigma_xz_static.end()); break;
    case Quantity::u_z: s.values.assign(r.u_z.begin(), r.u_z.end()); break;
    case Quantity::u_x: s.values.assign(r.u_x.begin(), r.u_x.end()); break;
    case Quantity::v_z: s.values.assign(r.v_z.begin(), r.v_z.end()); break;
    case Quantity::v_x: s.values.assign(r.v_x.begin(), r.v_x.end()); break;
  }
  return s;
}

namespace {

using cplx = std::complex<double>;

void check_signal(const LayerSignal& s) {
  if (s.n_samples < 2 || s.n_layers < 1 || s.values.size() != s.n_samples * std::size_t(s.n_layers))
    throw std::invalid_argument("signal: values must have shape [n_samples >= 2][n_layers >= 1], got " +
                                std::to_string(s.values.size()) + " values for " + std::to_string(s.n_samples) +
                                " x " + std::to_string(s.n_layers));
  if (!(s.interval > 0.0)) throw std::invalid_argument("signal: sampling interval must be > 0 s");
}

}  // namespace

TimeTransform time_transform(const LayerSignal& s, const TimeTransformOptions& o) {
  check_signal(s);
  const std::size_t S = s.n_samples, nf = S / 2 + 1;
  const int L = s.n_layers;
  std::vector<double> w(S, 1.0);
  if (o.window == Window::hann)
    for (std::size_t i = 0; i < S; ++i) {
      const double x = std::sin(std::numbers::pi * double(i) / double(S - 1));
      w[i] = x * x;
    }
  double* in = fftw_alloc_real(S);
  fftw_complex* out = fftw_alloc_complex(nf);
  fftw_plan plan = fftw_plan_dft_r2c_1d(int(S), in, out, FFTW_ESTIMATE);
  TimeTransform t;
  t.n_samples = S;
  t.n_layers = L;
  t.interval = s.interval;
  t.layer_spacing = s.layer_spacing;
  t.X.resize(nf * L);
  for (int l = 0; l < L; ++l) {
    double base = 0.0;
    switch (o.baseline) {
      case Baseline::none: break;
      case Baseline::given: base = s.static_value.empty() ? 0.0 : s.static_value.at(l); break;
      case Baseline::first_sample: base = s.at(0, l); break;
      case Baseline::time_mean:
        for (std::size_t i = 0; i < S; ++i) base += s.at(i, l);
        base /= double(S);
        break;
    }
    for (std::size_t i = 0; i < S; ++i) in[i] = w[i] * (s.at(i, l) - base);
    fftw_execute(plan);
    for (std::size_t m = 0; m < nf; ++m) t.X[m * L + l] = cplx(out[m][0], out[m][1]);
  }
  fftw_destroy_plan(plan);
  fftw_free(in);
  fftw_free(out);
  return t;
}

Spectrum power_spectrum(const LayerSignal& s, int layer, const TimeTransformOptions& o) {
  check_signal(s);
  if (layer < 0 || layer >= s.n_layers)
    throw std::invalid_argument("power_spectrum: layer " + std::to_string(layer) + " outside 0.." + std::to_string(s.n_layers - 1));
  LayerSignal one;
  one.n_samples = s.n_samples;
  one.n_layers = 1;
  one.interval = s.interval;
  one.values.resize(s.n_samples);
  for (std::size_t i = 0; i < s.n_samples; ++i) one.values[i] = s.at(i, layer);
  if (!s.static_value.empty()) one.static_value = {s.static_value.at(layer)};
  return power_spectrum(time_transform(one, o), 0);
}

Spectrum power_spectrum(const TimeTransform& t, int layer) {
  if (layer < 0 || layer >= t.n_layers)
    throw std::invalid_argument("power_spectrum: layer " + std::to_string(layer) + " outside 0.." + std::to_string(t.n_layers - 1));
  Spectrum sp;
  sp.df = 1.0 / (double(t.n_samples) * t.interval);
  for (std::size_t m = 0; m < t.n_freq(); ++m) {
    const cplx x = t.X[m * t.n_layers + layer];
    sp.frequency.push_back(double(m) * sp.df);
    sp.amplitude.push_back(std::abs(x));
    sp.power.push_back(std::norm(x));
  }
  return sp;
}

FrequencyMap frequency_map(const LayerSignal& s, const TimeTransformOptions& o) {
  return frequency_map(time_transform(s, o));
}

FrequencyMap frequency_map(const TimeTransform& t) {
  FrequencyMap fm;
  fm.n_layers = t.n_layers;
  fm.n_freq = t.n_freq();
  fm.df = 1.0 / (double(t.n_samples) * t.interval);
  for (std::size_t m = 0; m < fm.n_freq; ++m) fm.frequency.push_back(double(m) * fm.df);
  fm.amplitude.resize(t.X.size());
  for (std::size_t i = 0; i < t.X.size(); ++i) fm.amplitude[i] = std::abs(t.X[i]);
  return fm;
}

double highest_frequency(const std::vector<double>& f, const std::vector<double>& a, double rel) {
  if (f.size() != a.size() || f.size() < 2) throw std::invalid_argument("highest_frequency: need matching arrays of >= 2 values");
  double amax = 0.0;
  for (std::size_t m = 1; m < a.size(); ++m) amax = std::max(amax, a[m]);
  for (std::size_t m = a.size(); m-- > 1;)
    if (a[m] >= rel * amax && amax > 0.0) return f[m];
  return 0.0;
}

DispersionMap dispersion_map(const LayerSignal& s, const DispersionOptions& o) {
  return dispersion_map(time_transform(s, o.time), o);
}

DispersionMap dispersion_map(const TimeTransform& t, const DispersionOptions& o) {
  const std::vector<cplx>& X = t.X;
  const int first = o.first_layer, last = o.last_layer < 0 ? t.n_layers - 2 : o.last_layer;
  if (first < 0 || last >= t.n_layers || last - first + 1 < 2)
    throw std::invalid_argument("dispersion_map: layer range " + std::to_string(first) + ".." + std::to_string(last) +
                                " must hold >= 2 layers within 0.." + std::to_string(t.n_layers - 1));
  if (!(t.layer_spacing > 0.0)) throw std::invalid_argument("dispersion_map: layer spacing must be > 0 m");
  const int L = last - first + 1, NL = t.n_layers;
  const double h = t.layer_spacing;
  DispersionMap dm;
  dm.space = o.space;
  dm.n_freq = t.n_freq();
  dm.df = 1.0 / (double(t.n_samples) * t.interval);
  for (std::size_t m = 0; m < dm.n_freq; ++m) dm.frequency.push_back(double(m) * dm.df);

  if (o.space == SpaceTransform::sine) {
    dm.n_k = std::size_t(L);
    dm.dk = std::numbers::pi / ((L + 1) * h);
    for (int n = 1; n <= L; ++n) dm.wavenumber.push_back(n * dm.dk);
    double* in = fftw_alloc_real(L);
    double* outr = fftw_alloc_real(L);
    fftw_plan plan = fftw_plan_r2r_1d(L, in, outr, FFTW_RODFT00, FFTW_ESTIMATE);
    dm.amplitude.assign(dm.n_freq * dm.n_k, 0.0);
    std::vector<double> re(L), im(L);
    for (std::size_t m = 0; m < dm.n_freq; ++m) {
      for (int q = 0; q < L; ++q) in[q] = X[m * NL + first + q].real();
      fftw_execute(plan);
      // RODFT00 computes 2 sum_q x_q sin(pi (q+1)(n+1)/(L+1)); halve it.
      for (int n = 0; n < L; ++n) re[n] = 0.5 * outr[n];
      for (int q = 0; q < L; ++q) in[q] = X[m * NL + first + q].imag();
      fftw_execute(plan);
      for (int n = 0; n < L; ++n) im[n] = 0.5 * outr[n];
      for (int n = 0; n < L; ++n) dm.amplitude[m * dm.n_k + n] = std::hypot(re[n], im[n]);
    }
    fftw_destroy_plan(plan);
    fftw_free(in);
    fftw_free(outr);
    return dm;
  }

  const int M = o.space == SpaceTransform::fft ? L : 2 * L;
  dm.n_k = std::size_t(M / 2 + 1);
  dm.dk = 2.0 * std::numbers::pi / (M * h);
  for (std::size_t q = 0; q < dm.n_k; ++q) dm.wavenumber.push_back(double(q) * dm.dk);
  fftw_complex* in = fftw_alloc_complex(M);
  fftw_complex* out = fftw_alloc_complex(M);
  fftw_plan plan = fftw_plan_dft_1d(M, in, out, FFTW_FORWARD, FFTW_ESTIMATE);
  dm.amplitude.assign(dm.n_freq * dm.n_k, 0.0);
  for (std::size_t m = 0; m < dm.n_freq; ++m) {
    for (int q = 0; q < M; ++q) {
      const cplx x = q < L ? X[m * NL + first + q] : cplx(0.0, 0.0);
      in[q][0] = x.real();
      in[q][1] = x.imag();
    }
    fftw_execute(plan);
    auto mag2 = [&](int q) { return out[q][0] * out[q][0] + out[q][1] * out[q][1]; };
    for (std::size_t q = 0; q < dm.n_k; ++q) {
      const int qi = int(q), qm = (M - qi) % M;
      const double a2 = (qm == qi) ? mag2(qi) : mag2(qi) + mag2(qm);
      dm.amplitude[m * dm.n_k + q] = std::sqrt(a2);
    }
  }
  fftw_destroy_plan(plan);
  fftw_free(in);
  fftw_free(out);
  return dm;
}

fit::KfMapView kf_map(const DispersionMap& dm) {
  if (dm.frequency.size() != dm.n_freq || dm.wavenumber.size() != dm.n_k || dm.amplitude.size() != dm.n_freq * dm.n_k)
    throw std::invalid_argument("kf_map: dispersion map arrays do not match n_freq x n_k");
  return {dm.wavenumber, dm.frequency, dm.amplitude.data()};
}

MeanWavenumber mean_wavenumber(const DispersionMap& dm, const MeanWavenumberOptions& o) {
  return fit::mean_wavenumber(kf_map(dm), o);
}

WaveSpeedFit wave_speed(const MeanWavenumber& mk, double f_min, double f_max) {
  std::vector<double> w, k;
  for (std::size_t m = 0; m < mk.frequency.size(); ++m) {
    const double f = mk.frequency[m];
    if (f < f_min || f > f_max || !std::isfinite(mk.k_mean[m])) continue;
    w.push_back(2.0 * std::numbers::pi * f);
    k.push_back(mk.k_mean[m]);
  }
  const fit::LineFit line = fit::fit_line(w, k);
  WaveSpeedFit r;
  r.points = line.n;
  if (!line.defined || line.slope == 0.0) return r;
  r.speed = 1.0 / line.slope;
  r.intercept = line.intercept;
  r.r2 = line.r2;
  return r;
}

DispersionPoints dispersion_ridge(const DispersionMap& dm, double cutoff_factor) {
  return fit::ridge(kf_map(dm), cutoff_factor);
}

Transmission transmission(const FrequencyMap& fm, int ref, int fit_first, int fit_last) {
  if (ref < 0 || ref >= fm.n_layers) throw std::invalid_argument("transmission: reference layer outside 0.." + std::to_string(fm.n_layers - 1));
  const int last = fit_last < 0 ? fm.n_layers - 2 : fit_last;
  if (fit_first < 0 || last >= fm.n_layers || last <= fit_first)
    throw std::invalid_argument("transmission: fit layers " + std::to_string(fit_first) + ".." + std::to_string(last) + " invalid");
  Transmission t;
  t.n_freq = fm.n_freq;
  t.n_layers = fm.n_layers;
  t.reference_layer = ref;
  t.frequency = fm.frequency;
  t.ratio.assign(fm.amplitude.size(), 0.0);
  t.decay_per_layer.assign(fm.n_freq, std::numeric_limits<double>::quiet_NaN());
  std::vector<double> layer, log_a;
  for (std::size_t m = 0; m < fm.n_freq; ++m) {
    const double a0 = fm.at(m, ref);
    for (int l = 0; l < fm.n_layers; ++l) t.ratio[m * fm.n_layers + l] = a0 > 0.0 ? fm.at(m, l) / a0 : 0.0;
    layer.clear();
    log_a.clear();
    for (int l = fit_first; l <= last; ++l) {
      const double a = fm.at(m, l);
      if (!(a > 0.0)) continue;
      layer.push_back(double(l));
      log_a.push_back(std::log(a));
    }
    const fit::LineFit line = fit::fit_line(layer, log_a);
    if (line.defined) t.decay_per_layer[m] = -line.slope;
  }
  return t;
}

}  // namespace grainwave
