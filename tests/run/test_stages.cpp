// The run area without a subprocess: the typed summaries' JSON, the
// ensemble averages of pulse records and of modes files.
#include <catch2/catch.hpp>
#include <unistd.h>
#include <cmath>
#include <filesystem>

#include "grainwave/io/modes_file.hpp"
#include "grainwave/run/ensemble.hpp"
#include "grainwave/run/summary.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

using namespace grainwave;

PulseResult small_record(double scale, std::int64_t clapping) {
  PulseResult r;
  r.n_samples = 3;
  r.n_layers = 2;
  r.record_interval = 1e-6;
  r.time = {0.0, 1e-6, 2e-6};
  for_each_signal(r, [&](const char* name, const char*, PulseResult::Samples& v, SignalExtent e) {
    if (std::string(name) == "time") return;
    const std::size_t n = e == SignalExtent::layers ? 2 : e == SignalExtent::samples ? 3 : 6;
    v.resize(n);
    for (std::size_t k = 0; k < n; ++k) v[k] = scale * double(k + 1);
  });
  r.opened = {0, 1, 0};
  r.closed = {0, 0, 1};
  r.clapping_contacts = clapping;
  r.steps = 10;
  r.injected_energy = scale;
  r.max_energy_error = 1e-3 * scale;
  r.completed = true;
  return r;
}

}  // namespace

TEST_CASE("summaries: the JSON of a run holds the keys the report and docs/output-files.md name", "[unit]") {
  PulseSummary p;
  p.analysis.wave_speed_points = 4;
  p.analysis.gaps = {{1500.0, 2500.0}};  // Hz, written in kHz
  json j = to_json(p);
  CHECK_FALSE(j.contains("clapping_contacts"));  // no run: an ensemble's coherent average
  CHECK_FALSE(j.contains("coherent_average_of"));
  CHECK(j["analysis"]["wave_speed_points"] == 4);
  CHECK(j["analysis"]["gaps"][0]["lo_khz"] == 1.5);
  CHECK(j["analysis"]["gaps"][0]["hi_khz"] == 2.5);
  CHECK(j["analysis"]["sine_fit"].contains("f0_hz"));
  p.run = PulseRunSummary{};
  p.run->clapping_contacts = 7;
  p.coherent_average_of = 2;
  j = to_json(p);
  CHECK(j["clapping_contacts"] == 7);
  CHECK(j["coherent_average_of"] == 2);

  ModesSummary m;
  m.S.band_edge_khz = 9.5;
  m.S.transmission_gaps = {{9500.0, 12000.0}};
  j = to_json(m);
  CHECK(j["S"]["band_edge_khz"] == 9.5);
  CHECK(j["S"]["transmission_gaps"].size() == 1);
  CHECK(j["P"]["cutoff_gaps"].is_array());
  CHECK_FALSE(j.contains("dofs"));
  CHECK_FALSE(j.contains("realisations"));
  CHECK(&m.of(Polarisation::S) == &m.S);

  RunSummary r;
  r.header = {"0", "grainwave run x", "/x.toml", "x"};
  r.packing = PackingSummary{};
  r.packing->coordination = 9.5;
  j = to_json(r);
  CHECK(j["case"] == "/x.toml");
  CHECK(j["packing"]["coordination"] == 9.5);
  CHECK_FALSE(j["packing"].contains("relax"));  // a reused packing
  CHECK_FALSE(j.contains("pulse"));
  CHECK_FALSE(j.contains("report"));
}

TEST_CASE("average_pulses: the mean of every signal, the counts summed, the sample times kept", "[unit]") {
  const PulseResult a = small_record(1.0, 3), b = small_record(3.0, 4);
  const PulseResult m = average_pulses({a, b});
  for_each_signal(m, [&](const char* name, const char*, const PulseResult::Samples& v) {
    INFO(name);
    for (std::size_t k = 0; k < v.size(); ++k)
      CHECK(v[k] == (std::string(name) == "time" ? a.time[k] : 2.0 * double(k + 1)));
  });
  CHECK(m.clapping_contacts == 7);
  CHECK(m.steps == 20);
  CHECK(m.opened == std::vector<std::int64_t>{0, 2, 0});
  CHECK(m.injected_energy == 2.0);
  CHECK(m.max_energy_error == 3e-3);
  PulseResult shorter = small_record(1.0, 0);
  shorter.n_samples = 2;
  CHECK_THROWS_AS(average_pulses({a, shorter}), std::runtime_error);
  CHECK_THROWS_AS(average_pulses({}), std::invalid_argument);
}

TEST_CASE("average_modes: densities of two modes.h5 averaged on the first grid, written and read back", "[unit]") {
  const fs::path dir = fs::temp_directory_path() / ("grainwave-test-average-modes-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::vector<double> k = {1.0, 2.0}, f = {500.0, 1500.0, 2500.0, 3500.0};
  std::vector<fs::path> files;
  for (int i = 0; i < 2; ++i) {
    const double s = i + 1.0;
    const fs::path path = dir / ("modes-" + std::to_string(i) + ".h5");
    ModesFileWriter w(path.string(), "test", "");
    w.grid(k, f);
    w.spectra(std::vector<double>(4, s), std::vector<double>(8, s), std::vector<double>(8, 2 * s), 2, 4);
    w.commit();
    files.push_back(path);
  }
  Case c;
  const ModesSummary m = average_modes(c, files, dir);
  CHECK(m.realisations == 2);
  CHECK(m.bins.count == 4);
  CHECK_THAT(m.bins.width_hz, Catch::Matchers::WithinRel(1000.0, 1e-12));
  CHECK_FALSE(m.system);
  const ModesSpectra avg = read_modes_spectra((dir / "modes.h5").string());
  CHECK(avg.k == k);
  CHECK(avg.frequency == f);
  for (double x : avg.dos) CHECK(x == 1.5);
  for (double x : avg.S_P) CHECK(x == 1.5);
  for (double x : avg.S_S) CHECK(x == 3.0);
  const auto dominance = read_modes_dominance((dir / "modes.h5").string(), Polarisation::P);
  REQUIRE(dominance);
  CHECK(dominance->threshold == c.modes.gap_threshold);
  CHECK(dominance->dominance.size() == 4);
  CHECK_FALSE(read_mode_list((dir / "modes.h5").string()));
  fs::remove_all(dir);
}
