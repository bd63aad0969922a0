#include "grainwave/fit/gaps.hpp"

#include <cmath>
#include <stdexcept>

namespace grainwave::fit {

std::vector<BinRun> empty_runs(const std::vector<char>& empty, int begin, int end) {
  std::vector<BinRun> out;
  int b = begin;
  while (b < end) {
    if (!empty[std::size_t(b)]) {
      ++b;
      continue;
    }
    int e = b;
    while (e < end && empty[std::size_t(e)]) ++e;
    out.push_back({b, e});
    b = e;
  }
  return out;
}

Interval interval(const BinRun& run, const FrequencyBins& bins) {
  return {run.begin * bins.width(), run.end * bins.width()};
}

namespace {
std::vector<Interval> intervals(const std::vector<BinRun>& runs, const FrequencyBins& bins) {
  std::vector<Interval> out;
  out.reserve(runs.size());
  for (const BinRun& r : runs) out.push_back(interval(r, bins));
  return out;
}
}  // namespace

std::vector<Interval> transmission_gaps(const Eigen::MatrixXd& w, const Eigen::VectorXd& f, const FrequencyBins& bins,
                                        double threshold) {
  if (w.cols() != f.size()) throw std::invalid_argument("transmission_gaps: weights must have one column per mode");
  std::vector<char> empty(std::size_t(bins.nbins), 1);
  for (Eigen::Index j = 0; j < f.size(); ++j) {
    const int b = bins.bin(f[j]);
    if (b >= 0 && w.col(j).maxCoeff() >= threshold) empty[std::size_t(b)] = 0;
  }
  return intervals(empty_runs(empty, 0, bins.nbins), bins);
}

double transmission_band_edge(const std::vector<Interval>& gaps, const FrequencyBins& bins, double min_width_hz) {
  for (const Interval& g : gaps)
    if (g.lo_hz > 0.0 && g.width_hz() >= min_width_hz) return g.lo_hz;
  return bins.f_max;
}

std::vector<Interval> dos_gaps(const Eigen::VectorXd& f, const FrequencyBins& bins) {
  std::vector<char> empty(std::size_t(bins.nbins), 1);
  for (Eigen::Index j = 0; j < f.size(); ++j) {
    const int b = bins.bin(f[j]);
    if (b >= 0) empty[std::size_t(b)] = 0;
  }
  return intervals(empty_runs(empty, 0, bins.nbins), bins);
}

std::vector<Interval> cutoff_gaps(std::span<const double> mean_k, const FrequencyBins& bins) {
  if (mean_k.size() != std::size_t(bins.nbins)) throw std::invalid_argument("cutoff_gaps: need one mean wavenumber per bin");
  std::vector<char> empty(std::size_t(bins.nbins));
  for (int b = 0; b < bins.nbins; ++b) empty[std::size_t(b)] = std::isnan(mean_k[std::size_t(b)]);
  return intervals(empty_runs(empty, 0, bins.nbins), bins);
}

std::vector<Interval> dominance_gaps(const KfMapView& s, const FrequencyBins& bins, double threshold,
                                     double min_width_hz, Eigen::VectorXd* dominance) {
  const Eigen::Index nk = Eigen::Index(s.k.size());
  // The columns as Eigen vectors: the sums and maxima are Eigen's reductions,
  // in the order they had on SpectralFunction::S (the same memory).
  auto column = [&](int b) { return Eigen::Map<const Eigen::VectorXd>(s.amplitude + b * nk, nk); };
  Eigen::VectorXd R = Eigen::VectorXd::Zero(bins.nbins);
  for (int b = 0; b < bins.nbins; ++b) {
    const double total = column(b).cwiseMax(0.0).sum();
    R[b] = total > 0 ? column(b).maxCoeff() / total : 0.0;
  }
  // Bins below the lowest mode carry no weight at all: they are not a gap of
  // the band (the band starts at the lowest mode).
  int first = 0;
  while (first < bins.nbins && column(first).cwiseMax(0.0).sum() <= 0) ++first;
  std::vector<char> low(std::size_t(bins.nbins));
  for (int b = 0; b < bins.nbins; ++b) low[std::size_t(b)] = R[b] < threshold;
  std::vector<Interval> out;
  for (const BinRun& r : empty_runs(low, first, bins.nbins))
    if ((r.end - r.begin) * bins.width() >= min_width_hz) out.push_back(interval(r, bins));
  if (dominance) *dominance = R;
  return out;
}

double dominance_band_edge(const std::vector<Interval>& gaps, const FrequencyBins& bins) {
  return gaps.empty() ? bins.f_max : gaps.front().lo_hz;
}

std::vector<Interval> cutoff_gaps(std::span<const double> f, std::span<const double> k_mean, double f_max) {
  if (f.size() != k_mean.size()) throw std::invalid_argument("cutoff_gaps: need one mean wavenumber per frequency");
  const double df = f.size() > 1 ? f[1] - f[0] : 0.0;
  std::size_t end = 1;
  while (end < f.size() && f[end] <= f_max) ++end;
  std::vector<char> empty(f.size(), 0);
  for (std::size_t m = 1; m < end; ++m) empty[m] = std::isnan(k_mean[m]);
  std::vector<Interval> out;
  for (const BinRun& r : empty_runs(empty, 1, int(end)))
    out.push_back({f[std::size_t(r.begin)] - 0.5 * df, f[std::size_t(r.end - 1)] + 0.5 * df});
  return out;
}

double pulse_band_edge(const std::vector<Interval>& gaps, double f_max_hz, double min_lo_hz) {
  for (const Interval& g : gaps)
    if (g.lo_hz > min_lo_hz) return g.lo_hz;
  return f_max_hz;
}

}  // namespace grainwave::fit
