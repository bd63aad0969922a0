#pragma once
// (k, f) maps that both routes make (docs/theory.md sections 8 and 10): the
// modes route's spectral function S(k_n, f_b) on frequency bins
// (modes/spectrum.hpp SpectralFunction) and the pulse route's dispersion map
// |Y(k, f)| on the frequencies of the time transform (pulse/analysis.hpp
// DispersionMap).  Both store the nk values of one frequency together; a
// KfMapView looks at either without copying.  The cut-off weighted mean
// wavenumber and the ridge (the points for fit/sine.hpp) are computed here
// for both.
#include <cstddef>
#include <span>
#include <vector>

namespace grainwave {

/// Frequency grid of nbins equal bins on [0, f_max] [Hz] (the modes route's
/// axis of the DOS and of S(k, f); the gap rules of fit/gaps.hpp run on it).
struct FrequencyBins {
  double f_max = 0.0;
  int nbins = 0;
  double width() const { return f_max / nbins; }
  double centre(int b) const { return (b + 0.5) * width(); }
  /// Bin of f, or -1 outside [0, f_max).
  int bin(double f) const;
  /// centre(b), b = 0..nbins-1 [Hz].
  std::vector<double> centres() const;
};
FrequencyBins make_bins(double f_max_hz, int nbins);  ///< throws std::invalid_argument unless f_max > 0, nbins >= 1

}  // namespace grainwave

namespace grainwave::fit {

/// A (k, f) map: the coefficient of wavenumber k[q] at frequency f[m] is
/// amplitude[m * k.size() + q] (f increasing).  Views, not owners.
struct KfMapView {
  std::span<const double> k;          ///< [rad/m], nk
  std::span<const double> f;          ///< [Hz], nf
  const double* amplitude = nullptr;  ///< nf x nk values
  double at(std::size_t m, std::size_t q) const { return amplitude[m * k.size() + q]; }
};

/// Cut-off c = cutoff_factor x (mean of all coefficients with f in
/// [mean_f_min, mean_f_max], summed in the order of the map); per frequency,
/// the coefficient-weighted mean k of the coefficients above c (and with
/// k >= k_min); NaN where none passes (a gap).
struct MeanWavenumberOptions {
  double cutoff_factor = 6.0;   ///< the paper's 6
  double mean_f_min = 0.0;      ///< [Hz]
  double mean_f_max = 0.0;      ///< [Hz]; 0 -> up to the highest frequency (all coefficients)
  double k_min = 0.0;           ///< [rad/m]; coefficients below are ignored (the paper's k > 12 1/m variant)
};
struct MeanWavenumber {
  double cutoff = 0.0;             ///< c, same unit as the map
  std::vector<double> frequency;   ///< [n_freq] Hz (the map's f)
  std::vector<double> k_mean;      ///< [n_freq] rad/m, NaN in a gap
  std::vector<int> count;          ///< [n_freq] coefficients above the cut-off
};
/// Throws std::invalid_argument unless cutoff_factor > 0 and some
/// coefficient lies in the frequency range of the mean.
MeanWavenumber mean_wavenumber(const KfMapView& map, const MeanWavenumberOptions& options = {});

/// Ridge of a map on equally spaced frequencies (df = f[1] - f[0]): for every
/// k > 0 whose largest coefficient exceeds cutoff_factor x (mean of the whole
/// map), the frequency of that maximum, m, refined by the vertex delta of a
/// parabola through the logarithms of the coefficients at m - 1, m, m + 1
/// (when all are > 0 and it is concave): w = 2 pi (m + delta) df + 2 pi f[0].
/// k [rad/m], omega [rad/s], same length.
struct DispersionPoints {
  std::vector<double> k, omega;
};
DispersionPoints ridge(const KfMapView& map, double cutoff_factor = 6.0);

}  // namespace grainwave::fit
