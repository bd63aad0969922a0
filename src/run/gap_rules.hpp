#pragma once
// The gap and band-edge rules of the run's analyses, until they have their
// home beside the other gap finders.  Private to src/run.
#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <vector>

#include "grainwave/modes/spectrum.hpp"

namespace grainwave::gap_rules {

/// Intervals of bins where the mean wavenumber is NaN (no S above the cut-off).
inline std::vector<Interval> cutoff_gaps(const Eigen::VectorXd& mean_k, const FrequencyBins& bins) {
  std::vector<Interval> out;
  for (int b = 0; b < bins.nbins; ++b) {
    if (!std::isnan(mean_k[b])) continue;
    int e = b;
    while (e + 1 < bins.nbins && std::isnan(mean_k[e + 1])) ++e;
    out.push_back({b * bins.width() / 1e3, (e + 1) * bins.width() / 1e3});
    b = e;
  }
  return out;
}

/// Plane-wave dominance per bin: R(f) = max_n S(k_n, f) / sum_n S(k_n, f).
/// A crystal's modes each carry one wavenumber (R ~ 1); modes localised
/// along z spread over many (R ~ a few / nz).  Bins with R < threshold (and
/// spectral weight) do not transmit; the band edge is the start of the
/// first such run at least min_width wide.
inline std::vector<Interval> dominance_gaps(const SpectralFunction& s, const FrequencyBins& bins, double threshold,
                                            double min_width_hz, Eigen::VectorXd* dominance) {
  Eigen::VectorXd R = Eigen::VectorXd::Zero(bins.nbins);
  for (int b = 0; b < bins.nbins; ++b) {
    const double total = s.S.col(b).cwiseMax(0.0).sum();
    R[b] = total > 0 ? s.S.col(b).maxCoeff() / total : 0.0;
  }
  // Bins below the lowest mode carry no weight at all: they are not a gap of
  // the band (the band starts at the lowest mode).
  int first = 0;
  while (first < bins.nbins && s.S.col(first).cwiseMax(0.0).sum() <= 0) ++first;
  std::vector<Interval> out;
  for (int b = first; b < bins.nbins; ++b) {
    if (R[b] >= threshold) continue;
    int e = b;
    while (e + 1 < bins.nbins && R[e + 1] < threshold) ++e;
    if ((e + 1 - b) * bins.width() >= min_width_hz) out.push_back({b * bins.width() / 1e3, (e + 1) * bins.width() / 1e3});
    b = e;
  }
  if (dominance) *dominance = R;
  return out;
}

/// Runs of the pulse's frequencies (below f_max) where no coefficient passes the cut-off.
inline std::vector<Interval> pulse_gaps(const std::vector<double>& f, const std::vector<double>& k_mean, double f_max) {
  std::vector<Interval> out;
  const double df = f.size() > 1 ? f[1] - f[0] : 0.0;
  std::size_t m = 1;
  while (m < f.size() && f[m] <= f_max) {
    if (std::isnan(k_mean[m])) {
      std::size_t e = m;
      while (e + 1 < f.size() && f[e + 1] <= f_max && std::isnan(k_mean[e + 1])) ++e;
      out.push_back({(f[m] - 0.5 * df) / 1e3, (f[e] + 0.5 * df) / 1e3});
      m = e + 1;
    } else {
      ++m;
    }
  }
  return out;
}

/// The pulse's band edge: the first gap above 1 kHz (nullptr: none, the
/// band reaches the top of the analysed range, [analysis] cutoff_f_max).
inline const Interval* pulse_band_gap(const std::vector<Interval>& gaps) {
  for (const Interval& g : gaps)
    if (g.lo_khz > 1.0) return &g;
  return nullptr;
}

/// A slope through fewer than 3 mean-wavenumber points is no measurement: NaN.
inline double measured_speed(double speed, int points) {
  return points >= 3 ? speed : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace grainwave::gap_rules
