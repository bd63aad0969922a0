#pragma once
// Gaps and band edges of the (k, f) maps and spectra of both routes
// (docs/theory.md sections 8 and 10): the one home of every rule that turns
// bins or frequencies into intervals.  Frequencies are in Hz here; kHz only
// where summary.json is written, by khz().
#include <Eigen/Core>
#include <limits>
#include <span>
#include <vector>

#include "grainwave/fit/kf_map.hpp"

namespace grainwave::fit {

/// A frequency interval [lo_hz, hi_hz] [Hz].
struct Interval {
  double lo_hz = 0.0, hi_hz = 0.0;
  double width_hz() const { return hi_hz - lo_hz; }
};
/// kHz as summary.json writes them: hz / 1e3 (division, so lo_hz / 1e3 is
/// the value the gap rules wrote before they moved here).
constexpr double khz(double hz) { return hz / 1e3; }

/// Bins [begin, end).
struct BinRun {
  int begin = 0, end = 0;
};
/// Maximal runs of bins b in [begin, end) with empty[b] set.
std::vector<BinRun> empty_runs(const std::vector<char>& empty, int begin, int end);
/// The run's bins on the grid: [begin width, end width] [Hz].
Interval interval(const BinRun& run, const FrequencyBins& bins);

// ------------------------------------------------- modes route (bins)

/// Gaps of plane-wave transmission: maximal runs of bins in which no mode
/// has max_n w_n >= threshold (a mode counts as plane-wave-like when one
/// wavenumber carries at least that share of it).  weights (nk, nmodes),
/// frequency_hz (nmodes); bins use mode frequencies.
std::vector<Interval> transmission_gaps(const Eigen::MatrixXd& weights, const Eigen::VectorXd& frequency_hz,
                                        const FrequencyBins& bins, double threshold = 0.1);
/// Upper edge [Hz] of the low-frequency transmission band: the start of the
/// first gap above 0 Hz at least min_width_hz wide (narrower empty runs are
/// bins between neighbouring chain modes), or f_max when there is none.
double transmission_band_edge(const std::vector<Interval>& gaps, const FrequencyBins& bins,
                              double min_width_hz = 1e3);
/// Maximal runs of bins with zero modes.
std::vector<Interval> dos_gaps(const Eigen::VectorXd& frequency_hz, const FrequencyBins& bins);
/// Runs of bins where the mean wavenumber (nbins values) is NaN: no
/// coefficient above the cut-off.
std::vector<Interval> cutoff_gaps(std::span<const double> mean_k, const FrequencyBins& bins);
/// Plane-wave dominance per bin: R(f_b) = max_n S(k_n, f_b) / sum_n max(S(k_n, f_b), 0)
/// (0 for a bin without weight).  A crystal's modes each carry one
/// wavenumber (R ~ 1); modes localised along z spread over many (R ~ a few
/// / nz).  Gaps: maximal runs of bins with R < threshold, from the first bin
/// with weight on (the band starts at the lowest mode), at least min_width_hz
/// wide.  s: the map on the bins (s.f unused); dominance (optional): R, shape (nbins).
std::vector<Interval> dominance_gaps(const KfMapView& s, const FrequencyBins& bins, double threshold,
                                     double min_width_hz, Eigen::VectorXd* dominance = nullptr);
/// Band edge of the modes route: the start of the first dominance gap, or
/// f_max when there is none [Hz].
double dominance_band_edge(const std::vector<Interval>& dominance_gaps, const FrequencyBins& bins);

// ------------------------------------------- pulse route (frequencies)

/// Runs of the transform's frequencies f[m] (equally spaced by df = f[1] - f[0]),
/// m >= 1 and f[m] <= f_max_hz, where k_mean is NaN (no coefficient above the
/// cut-off): [f[first] - df/2, f[last] + df/2] [Hz].
std::vector<Interval> cutoff_gaps(std::span<const double> frequency_hz, std::span<const double> k_mean,
                                  double f_max_hz);
/// Upper edge of the pulse's low-frequency transmission band [Hz]: the start
/// of the first cut-off gap starting above min_lo_hz (the gaps at the lowest
/// frequencies, below 1 kHz, are the window's, not the packing's), or f_max_hz
/// (the top of the range of the cut-off mean) when there is none.
double pulse_band_edge(const std::vector<Interval>& cutoff_gaps, double f_max_hz, double min_lo_hz = 1e3);

// ----------------------------------------------------------- both routes

/// A slope through fewer than 3 mean-wavenumber points is no measurement.
constexpr int min_speed_points = 3;
/// speed when points >= min_speed_points, else NaN.
constexpr double measured_speed(double speed, int points) {
  return points >= min_speed_points ? speed : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace grainwave::fit
