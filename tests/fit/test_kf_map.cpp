// Tests of the (k, f) maps' mean wavenumber (fit/kf_map.hpp) and the bins.
#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "grainwave/fit/kf_map.hpp"

using namespace grainwave;

TEST_CASE("frequency bins: bin of f, centres", "[unit][fit]") {
  const FrequencyBins b = make_bins(10e3, 4);
  CHECK(b.width() == 2500.0);
  CHECK(b.bin(0.0) == 0);
  CHECK(b.bin(2499.0) == 0);
  CHECK(b.bin(2500.0) == 1);
  CHECK(b.bin(10e3) == -1);
  CHECK(b.bin(-1.0) == -1);
  const std::vector<double> c = b.centres();
  REQUIRE(c.size() == 4);
  CHECK(c[0] == 1250.0);
  CHECK(c[3] == 8750.0);
  CHECK_THROWS_AS(make_bins(10e3, 0), std::invalid_argument);
  CHECK_THROWS_AS(make_bins(-1.0, 3), std::invalid_argument);
}

TEST_CASE("mean wavenumber: cut-off, weighted mean, gaps, k_min, range of the mean", "[unit][fit]") {
  // 3 wavenumbers x 4 frequencies; amplitude(q, m) = a[m * 3 + q]
  const std::vector<double> k = {10.0, 20.0, 30.0}, f = {0.0, 1e3, 2e3, 3e3};
  const std::vector<double> a = {0, 0, 0,    // f = 0: nothing
                                 0, 12, 0,   // one coefficient: mean k = 20
                                 6, 0, 18,   // two: (6 10 + 18 30) / 24 = 25
                                 1, 1, 1};   // below the cut-off: a gap
  const fit::KfMapView map{k, f, a.data()};
  CHECK(map.at(2, 2) == 18.0);
  fit::MeanWavenumberOptions o;
  o.cutoff_factor = 1.0;  // c = mean of all = 39 / 12 = 3.25
  fit::MeanWavenumber mk = fit::mean_wavenumber(map, o);
  CHECK(mk.cutoff == Approx(39.0 / 12.0));
  REQUIRE(mk.k_mean.size() == 4);
  CHECK(std::isnan(mk.k_mean[0]));
  CHECK(mk.k_mean[1] == Approx(20.0));
  CHECK(mk.k_mean[2] == Approx(25.0));
  CHECK(std::isnan(mk.k_mean[3]));
  CHECK(mk.count[2] == 2);
  CHECK(mk.count[3] == 0);
  CHECK(mk.frequency == f);
  // the cut-off scales with the factor: at 6 x 3.25 = 19.5 nothing passes
  o.cutoff_factor = 6.0;
  mk = fit::mean_wavenumber(map, o);
  CHECK(mk.cutoff == Approx(19.5));
  CHECK(std::isnan(mk.k_mean[2]));
  // the mean over f in [1, 2] kHz only: c = 36 / 6 x 0.5 = 3; k_min drops k = 10
  o.cutoff_factor = 0.5;
  o.mean_f_min = 1e3;
  o.mean_f_max = 2e3;
  o.k_min = 15.0;
  mk = fit::mean_wavenumber(map, o);
  CHECK(mk.cutoff == Approx(3.0));
  CHECK(mk.k_mean[2] == Approx(30.0));
  CHECK(mk.count[2] == 1);
  o.mean_f_min = 5e3;
  o.mean_f_max = 6e3;
  CHECK_THROWS_AS(fit::mean_wavenumber(map, o), std::invalid_argument);
  o = {};
  o.cutoff_factor = 0.0;
  CHECK_THROWS_AS(fit::mean_wavenumber(map, o), std::invalid_argument);
}

TEST_CASE("ridge: the log-parabola vertex is exact for a Gaussian line shape", "[unit][fit]") {
  // per k_q a Gaussian in f centred between grid points at f_q = (10 + 3 q + 0.3) df;
  // ln of a Gaussian is a parabola, so the refined frequency is exact
  const double df = 100.0, f0 = 50.0;
  const std::vector<double> k = {0.0, 5.0, 10.0, 15.0};
  std::vector<double> f, a;
  for (int m = 0; m < 40; ++m) f.push_back(f0 + m * df);
  for (int m = 0; m < 40; ++m)
    for (std::size_t q = 0; q < k.size(); ++q) {
      const double x = (m - (10.0 + 3.0 * double(q) + 0.3)) / 2.0;
      a.push_back(q == 3 ? 1e-3 : std::exp(-0.5 * x * x));  // k_3: flat, below the cut-off
    }
  const fit::DispersionPoints p = fit::ridge({k, f, a.data()}, 2.0);
  REQUIRE(p.k.size() == 2);  // k = 0 is no wave; k_3 stays below 2 x the mean
  CHECK(p.k[0] == 5.0);
  CHECK(p.omega[0] / (2 * 3.141592653589793) == Approx(f0 + 13.3 * df).epsilon(1e-12));
  CHECK(p.omega[1] / (2 * 3.141592653589793) == Approx(f0 + 16.3 * df).epsilon(1e-12));
}
