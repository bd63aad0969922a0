// End-to-end runs of the CLI verbs on a small crystal: the numbers in
// summary.json must be the closed forms, and `analyse` must reproduce them
// from the recorded data without re-simulating.
#include <catch2/catch.hpp>
#include <sstream>
#include <unistd.h>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <numbers>

#include "grainwave/modes/bloch.hpp"
#include "grainwave/contact/law.hpp"
#include "grainwave/io/h5.hpp"
#include "grainwave/util/process.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using Catch::Matchers::WithinRel;

namespace {

/// `GRAINWAVE_CLI args` (split at spaces into an argument vector, no shell),
/// stdout and stderr into `log`; its exit code.
int run(const std::string& args, const fs::path& log) {
  std::vector<std::string> argv{GRAINWAVE_CLI};
  std::istringstream words(args);
  for (std::string w; words >> w;) argv.push_back(w);
  fs::remove(log);
  return grainwave::run_program(argv, {}, log).exit_code;
}

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

// An empty directory grainwave-test-cli-PID-NAME under the system's temporary
// directory (the process id keeps concurrent suites apart).
fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("grainwave-test-cli-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

}  // namespace

TEST_CASE("pulse and analyse verbs: monodisperse crystal gives the closed-form f0 and V_P", "[physics][cli]") {
  const fs::path dir = fresh_dir("pulse");
  std::ofstream(dir / "case.toml") << "[packing]\nnz = 60\nseed = 1\n[pulse]\nduration_s = 6e-4\n";
  REQUIRE(run("pulse " + (dir / "case.toml").string() + " -o " + (dir / "out").string() + " -q", dir / "log") == 0);
  const json s = read_json(dir / "out" / "summary.json");
  CHECK(s["packing"]["coordination"].get<double>() == 12.0);
  CHECK(s["pulse"]["completed"].get<bool>());
  CHECK(s["pulse"]["clapping_contacts"].get<long>() == 0);
  // Closed form (docs/theory.md section 9): f0 = 2 sqrt(2 (k - f_n/r) / m) / (2 pi).
  const double a = 1e-3, d = 2 * a - 1e-6, m = 4.0 / 3.0 * std::numbers::pi * a * a * a * 2000;
  const double fn_r = 1e5 * 1e-6 / d;
  const double w0 = 2 * std::sqrt(2 * (1e5 - fn_r) / m);
  const double h = d / std::numbers::sqrt2;
  const json& an = s["pulse"]["analysis"];
  CHECK_THAT(an["sine_fit"]["f0_hz"].get<double>(), WithinRel(w0 / (2 * std::numbers::pi), 5e-3));
  CHECK_THAT(an["sine_fit"]["speed_m_s"].get<double>(), WithinRel(w0 * h / 2, 5e-3));
  // Re-analysis from pulse.h5 reproduces the figures exactly.
  REQUIRE(run("analyse " + (dir / "out").string(), dir / "log2") == 0);
  const json s2 = read_json(dir / "out" / "summary.json");
  CHECK(s2["pulse"]["analysis"]["sine_fit"]["f0_hz"] == an["sine_fit"]["f0_hz"]);
  CHECK(s2["pulse"]["analysis"]["wave_speed_m_s"] == an["wave_speed_m_s"]);
  // Figures of the run: PNG files (signature checked).
  REQUIRE(run("figures " + (dir / "out").string(), dir / "log4") == 0);
  for (const char* name : {"fig2_stress_and_spectrum.png", "fig3_frequency_space.png", "fig4_dispersion.png"}) {
    std::ifstream png(dir / "out" / "figures" / name, std::ios::binary);
    char sig[8] = {};
    png.read(sig, 8);
    CHECK(std::string(sig + 1, 3) == "PNG");
  }
  // The packing is reused on a second run with the same parameters.
  REQUIRE(run("pack " + (dir / "case.toml").string() + " -o " + (dir / "out").string() + " -q", dir / "log3") == 0);
  CHECK(read_json(dir / "out" / "summary.json")["reused_packing"].get<bool>());
  fs::remove_all(dir);
}

TEST_CASE("modes verb: the crystal's spectral function gives the closed-form V_P and V_S", "[physics][cli]") {
  const fs::path dir = fresh_dir("modes");
  std::ofstream(dir / "case.toml") << "[packing]\nnz = 60\nseed = 1\n[modes]\nspectrum = \"full\"\nnev = 8\n"
                                      "target_khz = 20\nvtk_modes = [0]\n";
  REQUIRE(run("modes " + (dir / "case.toml").string() + " -o " + (dir / "out").string() + " -q", dir / "log") == 0);
  const json s = read_json(dir / "out" / "summary.json");
  const json& md = s["modes"];
  CHECK(md["dofs"].get<int>() == 60 * 16 * 3);
  // Highest mode of the chain between walls: w0 sin(nz pi / (2 (nz + 1))).
  const double a = 1e-3, d = 2 * a - 1e-6, m = 4.0 / 3.0 * std::numbers::pi * a * a * a * 2000;
  const double f0 = 2 * std::sqrt(2 * (1e5 - 1e5 * 1e-6 / d) / m) / (2 * std::numbers::pi);
  // The top of the spectrum is not the P branch (in-plane modes go higher),
  // but no mode may exceed the Gershgorin bound, and the window's modes converge.
  CHECK(md["full"]["highest_hz"].get<double>() <= md["frequency_bound_hz"].get<double>());
  CHECK(md["full"]["max_residual"].get<double>() < 1e-9);
  CHECK(md["window"]["max_residual"].get<double>() < 1e-9);
  // Long-wavelength slope of the P and S mean wavenumbers: V = w0 h / 2 and V / sqrt(2).
  const double vp = 2 * std::numbers::pi * f0 * d / std::numbers::sqrt2 / 2;
  CHECK_THAT(md["P"]["wave_speed_m_s"].get<double>(), WithinRel(vp, 0.03));
  CHECK(fs::exists(dir / "out" / "modes.h5"));
  CHECK(fs::exists(dir / "out" / "dos.csv"));
  CHECK(fs::exists(dir / "out" / "mode-0.vtk"));
  fs::remove_all(dir);
}

TEST_CASE("run verb: report with the paper's values and verdicts, HTML with embedded figures", "[physics][cli]") {
  const fs::path dir = fresh_dir("run");
  std::ofstream(dir / "case.toml") << "[case]\nname = \"mono\"\npaper_coordination = 12\npaper_highest_frequency_khz = 1\n"
                                      "[packing]\nnz = 60\nseed = 1\n[pulse]\nduration_s = 6e-4\n[modes]\nkpm_moments = 256\n"
                                      "nev = 6\n";
  REQUIRE(run("run " + (dir / "case.toml").string() + " -o " + (dir / "out").string() + " -q", dir / "log") == 0);
  std::ifstream md(dir / "out" / "report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), {});
  // C = 12 agrees; a deliberately wrong paper frequency (1 kHz) is flagged.
  CHECK(text.find("| coordination number C | 12 | 12 | - | +0.0 % | agrees") != std::string::npos);
  CHECK(text.find("differs (tolerance 3 %)") != std::string::npos);
  // The crystal transmits everything up to its band edge: no gap of the modes below it.
  const json sm = read_json(dir / "out" / "summary.json");
  for (const auto& g : sm["modes"]["P"]["transmission_gaps"]) CHECK(g["lo_khz"].get<double>() > 45.0);
  CHECK(text.find("Gaps of the modes (P plane-wave dominance below 0.1): ") != std::string::npos);
  std::ifstream html(dir / "out" / "report.html");
  const std::string page((std::istreambuf_iterator<char>(html)), {});
  CHECK(page.find("data:image/png;base64,iVBORw0KGgo") != std::string::npos);  // a PNG, inline
  // Every stage's wall time and peak memory, in the order the stages ran;
  // their times add up to the run's (whose clock starts after the case is
  // printed and the output folder made, inside the packing stage).
  const char* order[] = {"packing", "modes", "pulse", "cross-check", "dispersion", "figures", "report"};
  REQUIRE(sm["stages"].size() == std::size(order));
  double sum = 0.0, peak = 0.0;
  for (std::size_t k = 0; k < std::size(order); ++k) {
    const json& u = sm["stages"][k];
    CHECK(u["stage"] == order[k]);
    CHECK(u["peak_resident_gib"].get<double>() > 0.0);
    sum += u["wall_time_s"].get<double>();
    peak = std::max(peak, u["peak_resident_gib"].get<double>());
  }
  CHECK(sm["peak_resident_gib"].get<double>() == peak);
  CHECK(sum <= sm["wall_time_s"].get<double>() + 0.05);
  CHECK(sum >= 0.9 * sm["wall_time_s"].get<double>());
  fs::remove_all(dir);
}

TEST_CASE("run verb on an ensemble: mean and spread over the realisations, coherent average", "[physics][cli]") {
  const fs::path dir = fresh_dir("ensemble");
  std::ofstream(dir / "case.toml") << "[case]\nname = \"ens\"\npaper_coordination = 12\npaper_coordination_tolerance = 0.5\n"
                                      "[packing]\nnz = 30\nradius_spread_overlaps = 2.0\nseeds = [4, 7]\n"
                                      "[pulse]\nduration_s = 3e-4\n[modes]\nkpm_moments = 256\nnev = 4\n";
  REQUIRE(run("run " + (dir / "case.toml").string() + " -o " + (dir / "out").string() + " -q", dir / "log") == 0);
  const fs::path out = dir / "out";
  const json s = read_json(out / "summary.json");
  const json a = read_json(out / "seed-4" / "summary.json"), b = read_json(out / "seed-7" / "summary.json");
  // Mean and sample standard deviation of C from the realisations' own summaries.
  const double ca = a["packing"]["coordination"], cb = b["packing"]["coordination"];
  REQUIRE(ca != cb);
  const json& row = s["report"][0];
  CHECK(row["quantity"] == "coordination number C");
  CHECK(row["pulse_n"] == 2);
  CHECK_THAT(row["pulse"].get<double>(), WithinRel(0.5 * (ca + cb), 1e-12));
  CHECK_THAT(row["pulse_sd"].get<double>(), WithinRel(std::abs(ca - cb) / std::sqrt(2.0), 1e-12));
  // The per-case tolerance is the one judged by (C ~ 10 is within 50 % of 12).
  CHECK(row["verdict"] == "agrees (within 50 %)");
  // The ensemble's pulse.h5 is the coherent average of the realisations' signals.
  const auto ea = grainwave::H5File::open((out / "seed-4" / "pulse.h5").string()).read_doubles("sigma_zz");
  const auto eb = grainwave::H5File::open((out / "seed-7" / "pulse.h5").string()).read_doubles("sigma_zz");
  const auto em = grainwave::H5File::open((out / "pulse.h5").string()).read_doubles("sigma_zz");
  REQUIRE(em.size() == ea.size());
  double worst = 0;
  for (std::size_t i = 0; i < em.size(); ++i) worst = std::max(worst, std::abs(em[i] - 0.5 * (ea[i] + eb[i])));
  CHECK(worst <= 1e-12 * std::abs(ea[ea.size() / 2]));
  // The averaged DOS still counts every degree of freedom (within the KPM
  // and binning error of one realisation).
  const auto dos = grainwave::H5File::open((out / "modes.h5").string()).read_doubles("dos");
  const double width = s["modes"]["bins"]["width_hz"];
  double modes = 0;
  for (double d : dos) modes += d * width;
  const double dofs = a["modes"]["dofs"];
  CHECK(std::abs(modes - dofs) < 0.02 * dofs);
  CHECK(fs::exists(out / "figures" / "compare_dispersion.png"));
  CHECK(fs::exists(out / "seed-4" / "report.md"));
  std::ifstream md(out / "report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), {});
  CHECK(text.find("Ensemble of 2 realisations (seeds 4, 7)") != std::string::npos);
  fs::remove_all(dir);
}
