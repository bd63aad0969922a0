// Tests of the gap and band-edge rules of both routes (fit/gaps.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <vector>

#include "grainwave/fit/gaps.hpp"

using namespace grainwave;

namespace {
constexpr double NaN = std::numeric_limits<double>::quiet_NaN();
}

TEST_CASE("runs of empty bins and their intervals", "[unit][fit]") {
  const std::vector<char> e = {1, 1, 0, 1, 0, 0, 1, 1, 1};
  std::vector<fit::BinRun> r = fit::empty_runs(e, 0, 9);
  REQUIRE(r.size() == 3);
  CHECK((r[0].begin == 0 && r[0].end == 2));
  CHECK((r[1].begin == 3 && r[1].end == 4));
  CHECK((r[2].begin == 6 && r[2].end == 9));
  // a sub-range cuts the runs at its ends
  r = fit::empty_runs(e, 1, 7);
  REQUIRE(r.size() == 3);
  CHECK((r[0].begin == 1 && r[0].end == 2));
  CHECK((r[2].begin == 6 && r[2].end == 7));
  CHECK(fit::empty_runs(std::vector<char>(4, 0), 0, 4).empty());
  const FrequencyBins b = make_bins(9e3, 9);
  const fit::Interval i = fit::interval(r[2], b);
  CHECK(i.lo_hz == 6e3);
  CHECK(i.hi_hz == 7e3);
  CHECK(i.width_hz() == 1e3);
  CHECK(fit::khz(2500.0) == 2.5);
}

TEST_CASE("modes route: transmission, DOS, cut-off and dominance gaps, band edges", "[unit][fit]") {
  const FrequencyBins b = make_bins(10e3, 10);
  // 4 modes at 0.5, 1.5, 5.5, 9.5 kHz; the one at 5.5 kHz is no plane wave
  Eigen::VectorXd f(4);
  f << 0.5e3, 1.5e3, 5.5e3, 9.5e3;
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(3, 4);
  w(0, 0) = 1.0;
  w(1, 1) = 0.9;
  w.col(2).setConstant(0.05);
  w(2, 3) = 0.5;
  const auto dos = fit::dos_gaps(f, b);  // bins 2-4, 6-8 empty
  REQUIRE(dos.size() == 2);
  CHECK(dos[0].lo_hz == Approx(2e3));
  CHECK(dos[0].hi_hz == Approx(5e3));
  CHECK(dos[1].lo_hz == Approx(6e3));
  CHECK(dos[1].hi_hz == Approx(9e3));
  const auto tg = fit::transmission_gaps(w, f, b, 0.1);  // bin 5 joins: 2-9 kHz
  REQUIRE(tg.size() == 1);
  CHECK(tg[0].lo_hz == Approx(2e3));
  CHECK(tg[0].hi_hz == Approx(9e3));
  CHECK(fit::transmission_band_edge(tg, b) == Approx(2e3));
  CHECK(fit::transmission_band_edge(tg, b, 8e3) == b.f_max);  // no gap that wide
  // a gap from 0 Hz is below the band, not its edge
  CHECK(fit::transmission_band_edge({{0.0, 3e3}}, b) == b.f_max);
  // cut-off gaps: the runs of NaN of the mean wavenumber per bin
  const std::vector<double> mk = {NaN, 1, 2, NaN, NaN, 3, 4, 5, 6, NaN};
  const auto cg = fit::cutoff_gaps(mk, b);
  REQUIRE(cg.size() == 3);
  CHECK(cg[0].lo_hz == 0.0);
  CHECK(cg[0].hi_hz == Approx(1e3));
  CHECK(cg[1].lo_hz == Approx(3e3));
  CHECK(cg[1].hi_hz == Approx(5e3));
  CHECK(cg[2].hi_hz == Approx(10e3));
  // dominance R = max / sum per bin on a (k, f) map of 2 wavenumbers x 10 bins
  const std::vector<double> k = {1.0, 2.0};
  std::vector<double> S = {0, 0,  0, 0,  1, 0,  1, 1,  1, 1,  1, 1,  2, 0,  1, 3,  1, 1,  -1, 1};
  const fit::KfMapView map{k, b.centres(), S.data()};
  Eigen::VectorXd R;
  auto dg = fit::dominance_gaps(map, b, 0.6, 1e3, &R);
  CHECK(R[0] == 0.0);   // no weight
  CHECK(R[2] == 1.0);   // one wavenumber
  CHECK(R[3] == 0.5);   // shared by two
  CHECK(R[7] == 0.75);
  CHECK(R[9] == 1.0);   // negative (KPM) values are not weight
  // bins 0-1 carry no weight (below the band): the gaps are bins 3-5 and 8
  REQUIRE(dg.size() == 2);
  CHECK(dg[0].lo_hz == Approx(3e3));
  CHECK(dg[0].hi_hz == Approx(6e3));
  CHECK(dg[1].lo_hz == Approx(8e3));
  CHECK(fit::dominance_band_edge(dg, b) == Approx(3e3));
  // at least 2 kHz wide: only the first
  dg = fit::dominance_gaps(map, b, 0.6, 2e3);
  REQUIRE(dg.size() == 1);
  CHECK(fit::dominance_band_edge({}, b) == b.f_max);
}

TEST_CASE("pulse route: cut-off gaps of the transform frequencies and the band edge", "[unit][fit]") {
  // f_m = m 500 Hz; NaN at 0 (skipped: the static row), 1-1.5 kHz, 4 kHz, and from 6 kHz
  std::vector<double> f, k;
  for (int m = 0; m <= 14; ++m) {
    f.push_back(500.0 * m);
    const bool gap = m == 0 || m == 2 || m == 3 || m == 8 || m >= 12;
    k.push_back(gap ? NaN : 100.0);
  }
  auto g = fit::cutoff_gaps(f, k, 6.5e3);  // the runs stop at f_max
  REQUIRE(g.size() == 3);
  CHECK(g[0].lo_hz == 750.0);
  CHECK(g[0].hi_hz == 1750.0);
  CHECK(g[1].lo_hz == 3750.0);
  CHECK(g[1].hi_hz == 4250.0);
  CHECK(g[2].lo_hz == 5750.0);
  CHECK(g[2].hi_hz == 6750.0);
  // the band edge: the first gap starting above 1 kHz (750 Hz is the window's)
  CHECK(fit::pulse_band_edge(g, 6.5e3) == 3750.0);
  CHECK(fit::pulse_band_edge({{750.0, 1750.0}}, 6.5e3) == 6.5e3);
  CHECK(fit::pulse_band_edge(g, 6.5e3, 500.0) == 750.0);
  // the >= 3 points rule of a wave speed
  CHECK(fit::measured_speed(180.0, 3) == 180.0);
  CHECK(std::isnan(fit::measured_speed(180.0, 2)));
}
