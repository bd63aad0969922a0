#include "grainwave/fit/kf_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace grainwave {

int FrequencyBins::bin(double f) const {
  if (!(f >= 0.0) || f >= f_max) return -1;
  return std::min(nbins - 1, int(f / width()));
}

std::vector<double> FrequencyBins::centres() const {
  std::vector<double> c(std::size_t(std::max(nbins, 0)));
  for (int b = 0; b < nbins; ++b) c[std::size_t(b)] = centre(b);
  return c;
}

FrequencyBins make_bins(double f_max_hz, int nbins) {
  if (!(f_max_hz > 0.0)) throw std::invalid_argument("make_bins: f_max must be > 0 Hz");
  if (nbins < 1) throw std::invalid_argument("make_bins: nbins must be >= 1");
  return {f_max_hz, nbins};
}

}  // namespace grainwave

namespace grainwave::fit {

MeanWavenumber mean_wavenumber(const KfMapView& map, const MeanWavenumberOptions& o) {
  if (!(o.cutoff_factor > 0.0)) throw std::invalid_argument("mean_wavenumber: cutoff_factor must be > 0");
  const std::size_t nf = map.f.size(), nk = map.k.size();
  const double fmax = o.mean_f_max > 0.0 ? o.mean_f_max : std::numeric_limits<double>::infinity();
  double sum = 0.0;
  std::size_t cnt = 0;
  for (std::size_t m = 0; m < nf; ++m) {
    if (map.f[m] < o.mean_f_min || map.f[m] > fmax) continue;
    for (std::size_t q = 0; q < nk; ++q) {
      sum += map.at(m, q);
      ++cnt;
    }
  }
  if (cnt == 0) throw std::invalid_argument("mean_wavenumber: no coefficient in the frequency range of the mean");
  MeanWavenumber r;
  r.cutoff = o.cutoff_factor * sum / double(cnt);
  r.frequency.assign(map.f.begin(), map.f.end());
  r.k_mean.assign(nf, std::numeric_limits<double>::quiet_NaN());
  r.count.assign(nf, 0);
  for (std::size_t m = 0; m < nf; ++m) {
    double wa = 0.0, wk = 0.0;
    for (std::size_t q = 0; q < nk; ++q) {
      const double a = map.at(m, q);
      if (a > r.cutoff && map.k[q] >= o.k_min) {
        wa += a;
        wk += a * map.k[q];
        ++r.count[m];
      }
    }
    if (r.count[m] > 0 && wa > 0.0) r.k_mean[m] = wk / wa;
  }
  return r;
}

DispersionPoints ridge(const KfMapView& map, double cutoff_factor) {
  const std::size_t nf = map.f.size(), nk = map.k.size(), size = nf * nk;
  double sum = 0.0;
  for (std::size_t i = 0; i < size; ++i) sum += map.amplitude[i];
  const double c = cutoff_factor * sum / double(std::max<std::size_t>(1, size));
  const double df = nf > 1 ? map.f[1] - map.f[0] : 0.0, f0 = nf > 0 ? map.f[0] : 0.0;
  constexpr double pi = std::numbers::pi;
  DispersionPoints pts;
  for (std::size_t q = 0; q < nk; ++q) {
    std::size_t best = 0;
    double amax = -1.0;
    for (std::size_t m = 0; m < nf; ++m)
      if (map.at(m, q) > amax) {
        amax = map.at(m, q);
        best = m;
      }
    if (!(amax > c) || map.k[q] <= 0.0) continue;
    double frac = 0.0;
    if (best > 0 && best + 1 < nf) {
      const double a = map.at(best - 1, q), b = map.at(best, q), e = map.at(best + 1, q);
      if (a > 0.0 && e > 0.0) {
        const double la = std::log(a), lb = std::log(b), le = std::log(e);
        const double den = la - 2.0 * lb + le;
        if (den < 0.0) frac = 0.5 * (la - le) / den;
      }
    }
    pts.k.push_back(map.k[q]);
    pts.omega.push_back(2.0 * pi * (double(best) + frac) * df + 2.0 * pi * f0);
  }
  return pts;
}

}  // namespace grainwave::fit
