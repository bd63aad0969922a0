// Tests of the participation ratio per bin by spectrum slicing
// (modes/slicing.hpp) against a full dense diagonalisation of the paper's
// polydisperse column (Da = 2 delta_bar, relaxed), short: 4 x 4 x 20.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <numbers>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/modes/slicing.hpp"
#include "grainwave/modes/spectrum.hpp"
#include "grainwave/io/h5.hpp"
#include "grainwave/run/case.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"

#include "support/cli.hpp"

using namespace grainwave;

namespace {

struct Column {
  Packing p;
  ContactLaw law;
  DofMap dofs;
  SparseMatrix K;
  Eigen::VectorXd m;
  std::vector<int> layers;
  Modes dense;
  Eigen::VectorXd pr;
};

/// 4 x 4 x 20, radii a0 + U(-2 delta_bar, 2 delta_bar) (seed 1), relaxed;
/// all modes by the dense solver.
const Column& column() {
  static const Column c = [] {
    Column s;
    FccSpec spec;
    spec.nx = spec.ny = 4;
    spec.nz = 20;
    s.p = make_fcc(spec);
    randomise_radii(s.p, 2e-6, 1);
    ContactList cl(0.05e-3);
    cl.build(s.p);
    const RelaxReport r = relax(s.p, s.law, cl, RelaxOptions{});
    REQUIRE(r.converged);
    cl.build(s.p);
    const Structure st = analyse_structure(s.p, s.law, cl);
    s.dofs = make_dof_map(s.p, false, st.rattler);
    s.K = assemble_stiffness(s.p, s.law, cl, s.dofs);
    s.m = mass_diagonal(s.p, s.dofs);
    s.layers = dof_layers(s.p, s.dofs);
    ModeRequest rq;
    rq.solver = ModeSolver::dense;
    s.dense = solve_modes(s.K, s.m, rq);
    s.pr = participation_ratio(s.dofs, s.m, s.dense.vectors);
    return s;
  }();
  return c;
}

double omega2_of(double f) { return std::pow(2.0 * std::numbers::pi * f, 2); }

/// Dense modes per bin (by w^2 against the squared edges, as the inertia counts).
std::vector<std::vector<long>> dense_bins(const Column& c, const std::vector<double>& edges_hz) {
  std::vector<std::vector<long>> per(edges_hz.size() - 1);
  for (long j = 0; j < c.dense.omega2.size(); ++j)
    for (std::size_t b = 0; b + 1 < edges_hz.size(); ++b)
      if (c.dense.omega2[j] >= omega2_of(edges_hz[b]) && c.dense.omega2[j] < omega2_of(edges_hz[b + 1]))
        per[b].push_back(j);
  return per;
}

SliceOptions options(const Column& c, int bins, int per_slice) {
  SliceOptions o;
  o.f_lo_hz = 0.0;
  o.f_hi_hz = 1.02 * frequency_bound_hz(c.K, c.m);
  o.bins = bins;
  o.modes_per_slice = per_slice;
  o.window.dof_block = c.layers;
  return o;
}

void check_against_dense(const Column& c, const ParticipationBins& r) {
  const auto per = dense_bins(c, r.edges_hz);
  long total = 0;
  for (std::size_t b = 0; b < per.size(); ++b) {
    INFO("bin " << b);
    CHECK(r.count[b] == long(per[b].size()));
    CHECK(r.found[b] == r.count[b]);
    total += r.found[b];
    if (per[b].empty()) continue;
    double mean = 0;
    for (long j : per[b]) mean += c.pr[j];
    mean /= double(per[b].size());
    CHECK(std::abs(r.mean_pr[b] - mean) < 1e-8);
    CHECK(r.stderr_pr[b] == 0.0);
  }
  // every mode once: as many as the inertia counts in the band, and the
  // dense frequencies one to one (the band holds them all)
  CHECK(total == r.band_modes);
  REQUIRE(long(r.frequency_hz.size()) == c.dense.frequency.size());
  for (std::size_t i = 0; i < r.frequency_hz.size(); ++i)
    CHECK(std::abs(r.frequency_hz[i] - c.dense.frequency[long(i)]) < 1e-9 * c.dense.frequency.maxCoeff());
  for (std::size_t i = 1; i < r.frequency_hz.size(); ++i) CHECK(r.frequency_hz[i] > r.frequency_hz[i - 1]);
}

}  // namespace

TEST_CASE("inertia counts the modes below a shift, on both factor routes", "[slicing]") {
  const Column& c = column();
  const long n = c.dense.omega2.size();
  ModeRequest layers;
  layers.dof_block = c.layers;
  ModeRequest cholmod;
  cholmod.factor = ShiftFactor::cholmod;
  for (double q : {0.003, 0.25, 0.5, 0.77, 0.999}) {
    // a shift half way between two neighbouring eigenvalues
    const long j = std::clamp(long(q * double(n)), 1L, n - 1);
    const double sigma = 0.5 * (c.dense.omega2[j - 1] + c.dense.omega2[j]);
    CHECK(modes_below(c.K, c.m, sigma, layers) == j);
    CHECK(modes_below(c.K, c.m, sigma, cholmod) == j);
  }
  CHECK(modes_below(c.K, c.m, -1.0, layers) == 0);
  CHECK(modes_below(c.K, c.m, 1.01 * c.dense.omega2[n - 1], layers) == n);
}

TEST_CASE("PR per bin by slicing equals the dense diagonalisation; bins straddle slice boundaries", "[slicing]") {
  const Column& c = column();
  // 12 bins of ~80 modes, windows of at most 30: every bin is cut inside
  const ParticipationBins r = participation_by_slices(c.dofs, c.K, c.m, options(c, 12, 30));
  CHECK(r.band_modes == long(c.dofs.size()));
  CHECK(r.slices >= long(c.dofs.size()) / 30);
  CHECK(r.max_residual < 1e-9);
  CHECK(r.estimator == "all modes");
  check_against_dense(c, r);
  long hist = 0;
  for (long h : r.histogram) hist += h;
  CHECK(hist == r.band_modes);
}

TEST_CASE("PR per bin by slicing: windows spanning several bins, a band inside the spectrum", "[slicing]") {
  const Column& c = column();
  SliceOptions o = options(c, 60, 50);
  const ParticipationBins r = participation_by_slices(c.dofs, c.K, c.m, o);
  check_against_dense(c, r);
  // a band from 9 to 21 kHz: edges where the dense modes say
  o.f_lo_hz = 9e3;
  o.f_hi_hz = 21e3;
  o.bins = 7;
  o.modes_per_slice = 25;
  const ParticipationBins b = participation_by_slices(c.dofs, c.K, c.m, o);
  const auto per = dense_bins(c, b.edges_hz);
  long total = 0;
  for (std::size_t i = 0; i < per.size(); ++i) {
    CHECK(b.count[i] == long(per[i].size()));
    CHECK(b.found[i] == b.count[i]);
    double mean = 0;
    for (long j : per[i]) mean += c.pr[j];
    if (!per[i].empty()) CHECK(std::abs(b.mean_pr[i] - mean / double(per[i].size())) < 1e-8);
    total += long(per[i].size());
  }
  CHECK(long(b.frequency_hz.size()) == total);
  CHECK(b.band_modes == total);
}

TEST_CASE("sampled bins: the N modes nearest each bin's midpoint, every k-th bin, with the standard error", "[slicing]") {
  const Column& c = column();
  SliceOptions o = options(c, 8, 40);
  o.modes_per_bin = 6;
  o.bin_stride = 2;
  const ParticipationBins r = participation_by_slices(c.dofs, c.K, c.m, o);
  const auto per = dense_bins(c, r.edges_hz);
  for (std::size_t b = 0; b < per.size(); ++b) {
    INFO("bin " << b);
    CHECK(r.count[b] == long(per[b].size()));
    if (b % 2 == 1) {
      CHECK(r.found[b] == 0);
      CHECK(std::isnan(r.mean_pr[b]));
      continue;
    }
    if (long(per[b].size()) <= 6) {
      CHECK(r.found[b] == r.count[b]);
      continue;
    }
    // the 6 dense modes nearest the midpoint in w^2
    const double mid = 0.5 * (omega2_of(r.edges_hz[b]) + omega2_of(r.edges_hz[b + 1]));
    std::vector<long> idx = per[b];
    std::sort(idx.begin(), idx.end(), [&](long x, long y) {
      return std::abs(c.dense.omega2[x] - mid) < std::abs(c.dense.omega2[y] - mid);
    });
    idx.resize(6);
    double mean = 0, ss = 0;
    for (long j : idx) mean += c.pr[j];
    mean /= 6.0;
    for (long j : idx) ss += (c.pr[j] - mean) * (c.pr[j] - mean);
    const double sd = std::sqrt(ss / 5.0), N = double(per[b].size());
    CHECK(r.found[b] == 6);
    CHECK(std::abs(r.mean_pr[b] - mean) < 1e-8);
    CHECK(std::abs(r.std_pr[b] - sd) < 1e-7);
    CHECK(r.stderr_pr[b] == Approx(sd / std::sqrt(6.0) * std::sqrt(1.0 - 6.0 / N)).epsilon(1e-6));
  }
  CHECK(r.estimator.find("every 2nd bin") != std::string::npos);
}

TEST_CASE("the estimator of sampled bins names the stride as an ordinal", "[slicing]") {
  SliceOptions o;
  o.modes_per_bin = 0;
  for (auto [k, text] : {std::pair{2, "every 2nd bin"}, {3, "every 3rd bin"}, {4, "every 4th bin"},
                         {11, "every 11th bin"}, {12, "every 12th bin"}, {13, "every 13th bin"},
                         {21, "every 21st bin"}, {22, "every 22nd bin"}, {101, "every 101st bin"},
                         {111, "every 111th bin"}}) {
    o.bin_stride = k;
    CHECK(slice_estimator(o) == text);
  }
  o.bin_stride = 1;
  CHECK(slice_estimator(o) == "all modes");
}

TEST_CASE("slicing options out of range are refused before any work", "[slicing]") {
  const Column& c = column();
  const SliceOptions good = options(c, 4, 20);
  auto refused = [&](SliceOptions o) {
    CHECK_THROWS_AS(participation_by_slices(c.dofs, c.K, c.m, o), std::invalid_argument);
  };
  SliceOptions o = good;
  o.f_hi_hz = o.f_lo_hz;
  refused(o);
  o = good;
  o.f_lo_hz = -1.0;
  refused(o);
  o = good;
  o.bins = 0;
  refused(o);
  o = good;
  o.modes_per_slice = 0;
  refused(o);
  o = good;
  o.modes_per_bin = -1;
  refused(o);
  o = good;
  o.bin_stride = 0;
  refused(o);
}

namespace {

std::string case_error(const std::string& modes) {
  try {
    parse_case("[modes]\n" + modes, "bad.toml");
  } catch (const CaseError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("participation case keys: defaults, ranges, refused before any work", "[slicing]") {
  const Case d = parse_case("", "empty.toml");
  CHECK(d.modes.participation == "none");
  const Case c = parse_case("[modes]\nparticipation = \"slices\"\nparticipation_f_min_khz = 2\n"
                            "participation_f_max_khz = 30\nparticipation_bins = 14\nparticipation_modes_per_slice = 32\n"
                            "participation_modes_per_bin = 8\nparticipation_bin_stride = 3\n",
                            "ok.toml");
  CHECK(c.modes.participation == "slices");
  CHECK(c.modes.participation_f_min_hz == 2e3);
  CHECK(c.modes.participation_f_max_hz == 30e3);
  CHECK(c.modes.participation_bins == 14);
  CHECK(c.modes.participation_modes_per_slice == 32);
  CHECK(c.modes.participation_modes_per_bin == 8);
  CHECK(c.modes.participation_bin_stride == 3);
  auto refused = [](const std::string& text, const std::string& key) {
    const std::string e = case_error(text);
    INFO(e);
    CHECK(e.find("bad.toml:") != std::string::npos);
    CHECK(e.find(key) != std::string::npos);
  };
  refused("participation = \"all\"\n", "participation");
  refused("participation_bins = 10\n", "participation_bins");  // needs participation = "slices"
  const std::string on = "participation = \"slices\"\n";
  refused(on + "participation_bins = 0\n", "participation_bins");
  refused(on + "participation_modes_per_slice = 0\n", "participation_modes_per_slice");
  refused(on + "participation_modes_per_bin = -1\n", "participation_modes_per_bin");
  refused(on + "participation_bin_stride = 0\n", "participation_bin_stride");
  refused(on + "participation_f_min_khz = -1\n", "participation_f_min_khz");
  refused(on + "participation_f_min_khz = 10\nparticipation_f_max_khz = 5\n", "participation_f_max_khz");
  refused(on + "f_max_khz = 40\nparticipation_f_min_khz = 45\n", "participation_f_min_khz");
  refused(on + "participation_bins = 2.5\n", "participation_bins");
}

TEST_CASE("grainwave modes with participation = slices writes participation/ with units and the summary", "[slicing]") {
  const std::filesystem::path dir = test::fresh_test_dir("slicing");
  const std::string head = "[packing]\nnz = 12\nradius_spread_overlaps = 2\n[modes]\nspectrum = \"full\"\nnev = 0\n";
  std::ofstream(dir / "case.toml") << head << "participation = \"slices\"\nparticipation_bins = 6\n"
                                   << "participation_modes_per_slice = 40\n";
  const test::CliResult r = test::run_cli("modes " + (dir / "case.toml").string() + " -o " + (dir / "out").string() + " -q", dir);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const H5File f = H5File::open((dir / "out" / "modes.h5").string());
  const auto count = f.read_ints("participation/count");
  const auto found = f.read_ints("participation/found");
  const auto freq = f.read_doubles("participation/frequency");
  const auto full = f.read_doubles("full/frequency");
  REQUIRE(count.size() == 6);
  long total = 0;
  for (std::size_t b = 0; b < count.size(); ++b) {
    CHECK(found[b] == count[b]);
    total += long(count[b]);
  }
  // the band is the DOS bins' [0, f_max): every mode, the full spectrum's frequencies
  REQUIRE(total == long(full.size()));
  REQUIRE(freq.size() == full.size());
  for (std::size_t i = 0; i < freq.size(); ++i) CHECK(std::abs(freq[i] - full[i]) < 1e-9 * full.back());
  CHECK(f.unit("participation/edges") == "Hz");
  CHECK(f.unit("participation/mean_pr") == "1");
  const std::string summary = test::read_text(dir / "out" / "summary.json");
  CHECK(summary.find("\"participation\"") != std::string::npos);
  CHECK(summary.find("\"all modes\"") != std::string::npos);
  // an empty band is refused (exit code 2) before modes.h5 is written
  std::ofstream(dir / "bad.toml") << head << "participation = \"slices\"\nparticipation_f_min_khz = 900\n";
  const test::CliResult b = test::run_cli("modes " + (dir / "bad.toml").string() + " -o " + (dir / "bad").string() + " -q", dir);
  CHECK(b.exit_code == 2);
  CHECK(b.err.find("participation_f_min_khz") != std::string::npos);
  CHECK(!std::filesystem::exists(dir / "bad" / "modes.h5"));
  std::filesystem::remove_all(dir);
}
