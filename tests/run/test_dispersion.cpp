// `grainwave dispersion` on the monodisperse cases of cases/dispersion:
// the closed forms of docs/theory.md section 9 in summary.json and
// dispersion.h5, the branches and group velocities along Gamma-Z at every q,
// group velocities against finite differences off the symmetry lines, the
// rotational branches with tangential springs, refused input.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <numbers>
#include <nlohmann/json.hpp>
#include <sstream>

#include "grainwave/io/dispersion_file.hpp"
#include "grainwave/io/h5.hpp"
#include "grainwave/modes/bloch.hpp"
#include "grainwave/run/dispersion_stage.hpp"
#include "grainwave/util/errors.hpp"
#include "grainwave/util/process.hpp"

using namespace grainwave;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

fs::path scratch_dir(const std::string& what) {
  const fs::path d = fs::temp_directory_path() / ("gw-dispersion-" + what + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// `grainwave dispersion CASE -o OUT -q`; the exit code, the messages in LOG.
int run_dispersion(const fs::path& case_file, const fs::path& out, const fs::path& log) {
  return run_program({GRAINWAVE_CLI, "dispersion", case_file.string(), "-o", out.string(), "-q"}, {}, log).exit_code;
}

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

fs::path case_file(const std::string& name) { return fs::path(GRAINWAVE_SOURCE_DIR) / "cases" / "dispersion" / name; }

struct Expected {
  const char* file;
  double p_f0, s_f0;  // Hz; s_f0 = 0: no closed form
};

}  // namespace

TEST_CASE("grainwave dispersion gives the closed forms of the monodisperse crystal", "[physics][dispersion][cli]") {
  const fs::path dir = scratch_dir("closed");
  // docs/theory.md section 9 with the prestress term, a0 = 1 mm, delta_bar = 1 um, rho = 2000 kg/m^3
  for (const Expected e : {Expected{"mono_linear.toml", 49169.655733, 34750.791141},
                           Expected{"mono_friction.toml", 53864.905657, 0.0},
                           Expected{"mono_hertz.toml", 40400.364030, 28557.839379}}) {
    INFO(e.file);
    const fs::path out = dir / fs::path(e.file).stem();
    REQUIRE(run_dispersion(case_file(e.file), out, dir / "log.txt") == 0);
    const json s = read_json(out / "summary.json")["dispersion"];
    CHECK(rel(s["P"]["f0_hz"].get<double>(), e.p_f0) < 1e-9);
    CHECK(s["P"]["closed_form"]["f0_relative_difference"].get<double>() < 1e-12);
    CHECK(s["P"]["closed_form"]["speed_relative_difference"].get<double>() < 1e-12);
    CHECK(s["P"]["zone_boundary_polarisation"] == "P");
    const DispersionFile d = read_dispersion_h5((out / "dispersion.h5").string());
    REQUIRE(d.P.has_value());
    CHECK(rel(d.P->f0_hz, e.p_f0) < 1e-9);
    CHECK(rel(d.P->speed_m_s, d.P->omega0_rad_s * std::sqrt(0.5) * (2e-3 - 1e-6) / 2) < 1e-12);  // V = w0 h / 2
    if (e.s_f0 > 0) {
      CHECK(rel(s["S"]["f0_hz"].get<double>(), e.s_f0) < 1e-9);
      CHECK(s["S"]["closed_form"]["f0_relative_difference"].get<double>() < 1e-12);
      CHECK(s["S"]["closed_form"]["speed_relative_difference"].get<double>() < 1e-12);
      REQUIRE(d.S.has_value());
      CHECK(rel(d.S->f0_hz, e.s_f0) < 1e-9);
      CHECK(d.branches == 3);
    } else {
      CHECK_FALSE(d.S.has_value());
      CHECK(d.s_absent.find("no closed form") != std::string::npos);
      CHECK(s["S"].contains("closed_form_note"));
      CHECK_FALSE(s["S"].contains("closed_form"));
      CHECK(d.branches == 6);
    }
    // Every dataset has its unit; the csv has a header and one row per q.
    const H5File f = H5File::open((out / "dispersion.h5").string());
    for (const char* n : {"q", "distance", "frequency", "group_velocity", "polarisation", "corners", "gamma_z/q",
                          "gamma_z/frequency", "gamma_z/polarisation", "closed_form/P/f0_hz",
                          "closed_form/P/omega0_rad_s", "closed_form/P/speed_m_s"})
      CHECK_FALSE(f.unit(n).empty());
    CHECK(f.unit("frequency") == "Hz");
    CHECK(f.unit("group_velocity") == "m/s");
    CHECK(f.read_string_attribute("case_name") == fs::path(e.file).stem().string());
    CHECK_FALSE(f.read_string_attribute("law").empty());
    std::ifstream csv(out / "dispersion.csv");
    std::string line;
    std::getline(csv, line);
    CHECK(line.rfind("distance_rad_m,qx_rad_m,qy_rad_m,qz_rad_m,f1_hz", 0) == 0);
    std::size_t rows = 0;
    while (std::getline(csv, line)) ++rows;
    CHECK(rows == d.q_count);
    CHECK(fs::exists(out / "figures" / "dispersion_bands.png"));
  }
  fs::remove_all(dir);
}

TEST_CASE("dispersion.h5: Gamma-Z branches and group velocities equal the chain at every q", "[physics][dispersion][cli]") {
  const fs::path dir = scratch_dir("gz");
  for (const char* file : {"mono_linear.toml", "mono_friction.toml", "mono_hertz.toml"}) {
    INFO(file);
    const fs::path out = dir / fs::path(file).stem();
    REQUIRE(run_dispersion(case_file(file), out, dir / "log.txt") == 0);
    const DispersionFile d = read_dispersion_h5((out / "dispersion.h5").string());
    REQUIRE(d.corner_labels.size() >= 2);
    REQUIRE(d.corner_labels[0] == "G");
    REQUIRE(d.corner_labels[1] == "Z");
    const double h = (2e-3 - 1e-6) / std::sqrt(2.0), w0 = d.P->omega0_rad_s, V = d.P->speed_m_s;
    const std::size_t B = d.branches;
    for (std::size_t i = 0; i <= std::size_t(d.corners[1]); ++i) {
      const double q = d.q[3 * i + 2];
      REQUIRE(std::abs(d.q[3 * i]) + std::abs(d.q[3 * i + 1]) == 0.0);
      CHECK(std::abs(d.distance[i] - q) <= 1e-12 * std::numbers::pi / h);
      // the P band: polarisation P, w = w0 sin(q h/2), v = V cos(q h/2)
      std::size_t p = B;
      for (std::size_t b = 0; b < B; ++b)
        if (d.polarisation[i * B + b] == 0) p = b;
      INFO("q h / pi = " << q * h / std::numbers::pi);
      REQUIRE(p < B);
      CHECK(std::abs(2 * std::numbers::pi * d.frequency[i * B + p] - w0 * std::sin(0.5 * q * h)) <= 1e-9 * w0);
      // the last point of the segment (Z) belongs to Z-U: the slope along x is 0 there too (Z is a symmetry point)
      CHECK(std::abs(d.group_velocity[i * B + p] - V * std::cos(0.5 * q * h)) <= 1e-9 * V);
      if (d.S) {  // the S pair, the two lowest bands
        for (std::size_t b : {std::size_t(0), std::size_t(1)}) {
          CHECK(std::abs(2 * std::numbers::pi * d.frequency[i * B + b] - d.S->omega0_rad_s * std::sin(0.5 * q * h)) <=
                1e-9 * d.S->omega0_rad_s);
          CHECK(std::abs(d.group_velocity[i * B + b] - d.S->speed_m_s * std::cos(0.5 * q * h)) <= 1e-9 * V);
        }
      }
    }
    // gamma_z/ is the same Gamma-Z segment
    REQUIRE(d.gz_q.size() == std::size_t(d.corners[1]) + 1);
    for (std::size_t i = 0; i < d.gz_q.size(); ++i)
      for (std::size_t b = 0; b < B; ++b) CHECK(std::abs(d.gz_frequency[i * B + b] - d.frequency[i * B + b]) <= 1e-9);
  }
  fs::remove_all(dir);
}

TEST_CASE("dispersion with tangential springs: rotational branches, S coupled with th_y", "[physics][dispersion]") {
  Case c = load_case(case_file("mono_friction.toml").string());
  DispersionSummary s;
  const DispersionFile d = compute_dispersion(c, s);
  REQUIRE(d.branches == 6);
  std::size_t rotational = 0;
  for (std::int64_t code : d.polarisation) rotational += code == 2;
  CHECK(rotational > d.q_count);  // at least one rotation-dominated band at most q
  // Gamma-Z: the lower u_x-th_y band starts acoustic (S at Gamma) and is
  // rotational at Z, where the coupling vanishes (1 + exp(i pi) = 0) and
  // the u_x band is the chain with rotations held: k_n + 3 (k_t - f_n/r).
  CHECK(s.S.zone_boundary_polarisation == "R");
  const std::size_t last = d.gz_q.size() - 1;
  CHECK(d.gz_polarisation[last * 6 + 0] == 2);
  CHECK(d.gz_polarisation[0 * 6 + 0] == 1);  // S at Gamma
  const ChainClosedForm held = s_wave_closed_form(c.packing.fcc, c.contact, c.modes.prestress);
  bool found = false;
  for (std::size_t b = 0; b < 6; ++b)
    if (d.gz_polarisation[last * 6 + b] == 1) found = found || rel(d.gz_frequency[last * 6 + b], held.f0) < 1e-9;
  CHECK(found);
  // the long-wave S speed lies between the frictionless one and that with rotations held
  const ChainClosedForm free_s = s_wave_closed_form(c.packing.fcc, ContactLaw{}, c.modes.prestress);
  CHECK(s.S.speed_m_s > free_s.speed);
  CHECK(s.S.speed_m_s < held.speed);
}

TEST_CASE("dispersion.h5 group velocities equal finite differences of the branches along in-plane paths",
          "[physics][dispersion]") {
  for (const char* file : {"mono_linear.toml", "mono_friction.toml"}) {
    INFO(file);
    Case c = load_case(case_file(file).string());
    c.dispersion.path = {"G", "K", "W", "X", "L"};  // off Gamma-Z, in-plane and oblique
    c.dispersion.points_per_segment = 2000;
    DispersionSummary s;
    const DispersionFile d = compute_dispersion(c, s);
    const std::size_t B = d.branches;
    int checked = 0;
    for (std::size_t i = 1; i + 1 < d.q_count; ++i) {
      bool corner = false;
      for (std::int64_t k : d.corners) corner = corner || std::int64_t(i) == k;
      if (corner) continue;  // the direction turns there
      for (std::size_t b = 0; b < B; ++b) {
        // bands nearer than 1 % of f_max may cross between neighbours: skipped
        double gap = 1e300;
        for (std::size_t o = 0; o < B; ++o)
          if (o != b)
            for (std::size_t j : {i - 1, i, i + 1})
              gap = std::min(gap, std::abs(d.frequency[j * B + o] - d.frequency[j * B + b]));
        if (gap < 500.0) continue;
        const double fd = 2 * std::numbers::pi * (d.frequency[(i + 1) * B + b] - d.frequency[(i - 1) * B + b]) /
                          (d.distance[i + 1] - d.distance[i - 1]);
        CHECK(std::abs(d.group_velocity[i * B + b] - fd) <= 1e-5 * d.P->speed_m_s);
        ++checked;
      }
    }
    CHECK(checked > int(d.q_count));
  }
}

TEST_CASE("grainwave dispersion refuses a bad [dispersion] with exit code 2 and writes nothing", "[cli][dispersion]") {
  const fs::path dir = scratch_dir("bad");
  const fs::path corpus = fs::path(GRAINWAVE_SOURCE_DIR) / "tests" / "fuzz";
  int files = 0;
  for (auto& e : fs::directory_iterator(corpus)) {
    if (e.path().filename().string().rfind("dispersion-", 0) != 0) continue;
    ++files;
    const fs::path out = dir / e.path().stem();
    const fs::path log = dir / "log.txt";
    INFO(e.path().filename().string());
    CHECK(run_dispersion(e.path(), out, log) == 2);
    CHECK_FALSE(fs::exists(out));
    std::ifstream in(log);
    std::stringstream text;
    text << in.rdbuf();
    CHECK(text.str().find(e.path().filename().string()) != std::string::npos);
  }
  CHECK(files >= 6);
  fs::remove_all(dir);
}

TEST_CASE("grainwave figures redraws dispersion_bands.png from dispersion.h5", "[cli][dispersion]") {
  const fs::path dir = scratch_dir("fig");
  const fs::path out = dir / "mono";
  REQUIRE(run_dispersion(case_file("mono_friction.toml"), out, dir / "log.txt") == 0);
  fs::remove(out / "figures" / "dispersion_bands.png");
  REQUIRE(run_program({GRAINWAVE_CLI, "figures", out.string()}, {}, dir / "log.txt").exit_code == 0);
  CHECK(fs::file_size(out / "figures" / "dispersion_bands.png") > 1000);
  fs::remove_all(dir);
}

TEST_CASE("a damaged dispersion.h5 is refused by its reader, naming the file", "[unit][dispersion]") {
  const fs::path dir = scratch_dir("damaged");
  Case c = load_case(case_file("mono_linear.toml").string());
  c.dispersion.points_per_segment = 5;
  DispersionSummary s;
  const DispersionFile good = compute_dispersion(c, s);
  const std::string path = (dir / "dispersion.h5").string();
  write_dispersion_h5(path, good, "test", c.text);
  CHECK(read_dispersion_h5(path).q_count == good.q_count);
  auto refused = [&](const char* what, const std::function<void(DispersionFile&)>& damage) {
    DispersionFile d = good;
    damage(d);
    write_dispersion_h5(path, d, "test", c.text);
    INFO(what);
    CHECK_THROWS_AS(read_dispersion_h5(path), InputError);
    try {
      read_dispersion_h5(path);
    } catch (const InputError& e) {
      CHECK(std::string(e.what()).find(path) != std::string::npos);
    }
  };
  refused("corners not increasing", [](DispersionFile& d) { std::swap(d.corners[1], d.corners[2]); });
  refused("corner outside q", [](DispersionFile& d) { d.corners.back() = std::int64_t(d.q_count); });
  refused("a label missing", [](DispersionFile& d) { d.corner_labels.pop_back(); });
  refused("polarisation code", [](DispersionFile& d) { d.polarisation[4] = 7; });
  refused("negative frequency", [](DispersionFile& d) { d.frequency[5] = -1.0; });
  refused("NaN group velocity", [](DispersionFile& d) { d.group_velocity[2] = std::nan(""); });
  fs::remove_all(dir);
}
