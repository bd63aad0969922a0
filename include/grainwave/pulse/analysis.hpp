#pragma once
// Analyses of recorded layer signals (docs/theory.md section 10), with FFTW3;
// the fits, the mean wavenumber and the ridge are fit/'s (fit/kf_map.hpp,
// fit/line.hpp, fit/sine.hpp), shared with the modes route.
//
// Conventions.  A signal x(s, l) is sampled at t_s = s dt_rec, s = 0..S-1, in
// layers l = 0..L-1.  Before any transform the static value is removed
// (Baseline, default: the recorded static stress / zero displacement) and a
// window w_s is applied (Window, default Hann, w_s = sin^2(pi s / (S - 1))).
// Time transform: X(l, f_m) = sum_s w_s x(s, l) exp(-2 pi i m s / S),
// f_m = m / (S dt_rec), m = 0..S/2 (frequency step 1/T, T = S dt_rec).
// Amplitudes are |X| (unnormalised; every cut-off below is relative, so the
// scale cancels).  All frequencies are in Hz, angular wavenumbers k = 2 pi /
// lambda in rad/m, angular frequencies w = 2 pi f in rad/s.
#include <complex>
#include <string>
#include <vector>

#include "grainwave/fit/kf_map.hpp"
#include "grainwave/fit/sine.hpp"
#include "grainwave/fit/velocity.hpp"
#include "grainwave/pulse/record.hpp"

namespace grainwave {

/// Window applied in time before the transform.
enum class Window { none, hann };
/// What is subtracted from each layer's signal before the transform.
enum class Baseline {
  none,          ///< nothing
  given,         ///< LayerSignal::static_value (the state before the source acts)
  first_sample,  ///< x(0, l)
  time_mean,     ///< mean over the samples of x(., l)
};
std::string to_string(Window w);
std::string to_string(Baseline b);

/// One recorded quantity of all layers.
struct LayerSignal {
  std::size_t n_samples = 0;
  int n_layers = 0;
  double interval = 0.0;             ///< sampling interval [s]
  double layer_spacing = 0.0;        ///< h [m]
  std::vector<double> values;        ///< [n_samples][n_layers], row-major
  std::vector<double> static_value;  ///< [n_layers] (Baseline::given); empty = zero
  double at(std::size_t s, int l) const { return values[s * n_layers + l]; }
};

enum class Quantity { sigma_zz, sigma_xz, u_z, u_x, v_z, v_x };
std::string to_string(Quantity q);
/// The quantity from a pulse run; static value = the recorded static stress
/// for sigma_*, zero for displacements and velocities.
LayerSignal layer_signal(const PulseResult& result, Quantity q);

struct TimeTransformOptions {
  Window window = Window::hann;
  Baseline baseline = Baseline::given;
};

/// The time transform X(l, f_m) of every layer of a signal, m = 0..S/2:
/// what the spectra and maps below are made of.  Computed once, it serves
/// them all (analyse in run/pulse_stage.cpp); each function taking a signal
/// computes it itself.
struct TimeTransform {
  std::size_t n_samples = 0;  ///< S
  int n_layers = 0;
  double interval = 0.0;       ///< sampling interval [s]
  double layer_spacing = 0.0;  ///< h [m]
  std::vector<std::complex<double>> X;  ///< [S/2 + 1][n_layers], row-major
  std::size_t n_freq() const { return n_samples / 2 + 1; }
};
TimeTransform time_transform(const LayerSignal& signal, const TimeTransformOptions& options = {});

/// Spectrum of one layer: frequency [Hz], |X| and |X|^2, each [n_freq], n_freq = S/2 + 1.
struct Spectrum {
  double df = 0.0;  ///< 1 / (S dt_rec) [Hz]
  std::vector<double> frequency, amplitude, power;
};
Spectrum power_spectrum(const LayerSignal& signal, int layer, const TimeTransformOptions& options = {});
Spectrum power_spectrum(const TimeTransform& transform, int layer);

/// Frequency-space map: |X(l, f)| for every layer, amplitude [n_freq][n_layers].
struct FrequencyMap {
  std::size_t n_freq = 0;
  int n_layers = 0;
  double df = 0.0;
  std::vector<double> frequency;  ///< [n_freq] Hz
  std::vector<double> amplitude;  ///< [n_freq][n_layers]
  double at(std::size_t m, int l) const { return amplitude[m * n_layers + l]; }
};
FrequencyMap frequency_map(const LayerSignal& signal, const TimeTransformOptions& options = {});
FrequencyMap frequency_map(const TimeTransform& transform);

/// Highest frequency [Hz] whose amplitude is >= rel_threshold x the largest
/// amplitude (over f > 0).  freq and amp have the same length.
double highest_frequency(const std::vector<double>& freq, const std::vector<double>& amp, double rel_threshold = 1e-2);

/// Transform over layers, applied to X(l, f) of layers first..last (L of them):
///  fft:      Y_m = sum_l X_l exp(-2 pi i m l / L), k_m = 2 pi m / (L h), m = 0..L/2,
///            dk = 2 pi / (L h) (3.54 x 2 pi 1/m for 200 layers);
///  zero_pad: the same on the layers padded with L zeros, k_m = pi m / (L h), m = 0..L, dk = pi / (L h);
///  sine:     Y_n = sum_{q=1..L} X_q sin(pi n q / (L + 1)), k_n = pi n / ((L + 1) h), n = 1..L,
///            dk = pi / L_z with L_z = (L + 1) h the distance between the walls
///            (lambda_max = 2 L_z: the paper's 1/(2 L_z) = 1.77 1/m); it is the
///            exact normal-mode basis of a chain of L layers between fixed walls.
/// For fft and zero_pad the +k and -k coefficients (waves running up and
/// down) are combined as sqrt(|Y_k|^2 + |Y_-k|^2).
enum class SpaceTransform { fft, zero_pad, sine };
std::string to_string(SpaceTransform s);
SpaceTransform space_transform_from_string(const std::string& s);  ///< "fft", "zero_pad", "sine"

struct DispersionOptions {
  TimeTransformOptions time;
  SpaceTransform space = SpaceTransform::sine;
  int first_layer = 1;   ///< first layer used (default 1: first mobile layer)
  int last_layer = -1;   ///< last layer used; -1 -> n_layers - 2 (last mobile layer)
};

/// Dispersion map |Y(k, f)|, amplitude [n_freq][n_k].
struct DispersionMap {
  std::size_t n_freq = 0, n_k = 0;
  double df = 0.0;                 ///< [Hz]
  double dk = 0.0;                 ///< k step [rad/m]
  SpaceTransform space = SpaceTransform::sine;
  std::vector<double> frequency;   ///< [n_freq] Hz
  std::vector<double> wavenumber;  ///< [n_k] rad/m
  std::vector<double> amplitude;   ///< [n_freq][n_k]
  double at(std::size_t m, std::size_t q) const { return amplitude[m * n_k + q]; }
};
DispersionMap dispersion_map(const LayerSignal& signal, const DispersionOptions& options = {});
/// The same from the time transform (options.time is not used: the
/// transform was made with its own).
DispersionMap dispersion_map(const TimeTransform& transform, const DispersionOptions& options = {});

/// The map as a (k, f) map of fit/kf_map.hpp (a view of dm's vectors).
fit::KfMapView kf_map(const DispersionMap& map);
/// fit::mean_wavenumber on the map: cut-off c = cutoff_factor x (mean of all
/// coefficients with f in [mean_f_min, mean_f_max]); per frequency, the
/// |Y|-weighted mean k of the coefficients above c (and with k >= k_min); NaN
/// where none passes (a gap).
using fit::MeanWavenumber;
using fit::MeanWavenumberOptions;
MeanWavenumber mean_wavenumber(const DispersionMap& map, const MeanWavenumberOptions& options = {});

/// Wave speed from the mean-wavenumber points in [f_min, f_max]: least squares
/// (fit::fit_line) of k = w / V + k0 (k is the measured quantity, w = 2 pi f
/// the grid), V [m/s]; all zero but points when the line is undefined or flat.
struct WaveSpeedFit {
  double speed = 0.0;      ///< V [m/s]
  double intercept = 0.0;  ///< k0 [rad/m]
  int points = 0;
  double r2 = 0.0;         ///< coefficient of determination of the k(w) fit
};
WaveSpeedFit wave_speed(const MeanWavenumber& mk, double f_min = 2e3, double f_max = 8e3);

/// Ridge of a dispersion map (fit::ridge on kf_map(map)): for every k column
/// whose largest coefficient exceeds cutoff_factor x (mean of the whole map),
/// the frequency of that maximum refined by a Gaussian (log-parabola) through
/// the three bins around it.  k [rad/m], omega [rad/s], same length.
using fit::DispersionPoints;
DispersionPoints dispersion_ridge(const DispersionMap& map, double cutoff_factor = 6.0);

/// The sine-dispersion fit w = w0 |sin(h k / 2)| of a ridge (fit/sine.hpp).
using fit::fit_sine;
using fit::SineDispersionFit;
/// Phase and group velocity along the ridge (fit/velocity.hpp).
using fit::RidgeVelocity;

/// Transmission with distance from the source: ratio(f, l) = |X(l, f)| / |X(ref, f)|
/// [n_freq][n_layers] (0 where the reference is 0), and per frequency the
/// decay rate alpha [1/layer] of a least-squares fit (fit::fit_line)
/// ln|X(l, f)| = a - alpha l over the layers fit_first..fit_last with |X| > 0.
struct Transmission {
  std::size_t n_freq = 0;
  int n_layers = 0;
  int reference_layer = 1;
  std::vector<double> frequency;        ///< [n_freq] Hz
  std::vector<double> ratio;            ///< [n_freq][n_layers]
  std::vector<double> decay_per_layer;  ///< [n_freq] 1/layer
};
Transmission transmission(const FrequencyMap& map, int reference_layer = 1, int fit_first = 1, int fit_last = -1);

}  // namespace grainwave
