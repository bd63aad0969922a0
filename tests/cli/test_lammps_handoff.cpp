// export-lammps / import-lammps (run/lammps_handoff.hpp, docs/lammps.md):
// the refusals, the import of a synthetic LAMMPS output against closed
// forms, bad output refused with file and line, and -- when lmp and mpirun
// are installed -- LAMMPS's run of the exported deck against grainwave's
// own pulse.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "grainwave/io/h5.hpp"
#include "grainwave/io/pulse_file.hpp"
#include "grainwave/util/process.hpp"
#include "support/cli.hpp"

using namespace grainwave;
using namespace grainwave::test;
namespace fs = std::filesystem;

namespace {

const char* const poly50 =
    "[case]\nname = \"handoff-test\"\n"
    "[packing]\nnx = 4\nny = 4\nnz = 50\nradius_spread_overlaps = 2.0\nseed = 1\n"
    "[contact]\nmodel = \"linear\"\nk_N_m = 1e5\n[pulse]\nduration_s = 2e-4\nrecord_interval_s = 1e-6\n";

fs::path write_case(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

/// Relative L2 difference of layer l's signal about its value at t = 0 (the
/// wave alone, not the static stress).
double wave_difference(const PulseResult& a, const PulseResult& b, const PulseResult::Samples PulseResult::*q, int l) {
  REQUIRE(a.n_samples == b.n_samples);
  double num = 0, den = 0;
  for (std::size_t s = 0; s < a.n_samples; ++s) {
    const double x = a.at(a.*q, s, l) - a.at(a.*q, 0, l), y = b.at(b.*q, s, l) - b.at(b.*q, 0, l);
    num += (x - y) * (x - y);
    den += x * x;
  }
  return std::sqrt(num / den);
}

bool lammps_available() {
  if (program_available("lmp") && program_available("mpirun")) return true;
  WARN("skipped: lmp or mpirun is not installed (apt-get install lammps openmpi-bin)");
  return false;
}

/// mpirun -np 2 lmp -in in.pulse in DIR (argument vector, no shell).
ProgramResult run_lammps(const fs::path& dir) {
  return run_program({"mpirun", "--allow-run-as-root", "-np", "2", "lmp", "-in", "in.pulse", "-log", "log.lammps",
                      "-screen", "none"},
                     dir, dir / "mpirun.out");
}

}  // namespace

TEST_CASE("export-lammps refuses what LAMMPS cannot reproduce: exit 2, nothing written", "[lammps][cli]") {
  const fs::path dir = fresh_test_dir("lammps-refuse");
  struct Refusal {
    const char* name;
    std::string text;
    const char* says;
  };
  const std::string base = "[packing]\nnz = 5\nradius_spread_overlaps = 2.0\n";
  const std::vector<Refusal> cases = {
      {"friction", base + "[contact]\ntangential = true\n", "tangential = true"},
      {"tone", base + "[pulse]\nsource = \"tone\"\n", "source = \"tone\""},
      {"bonded", base + "[pulse]\ncontacts = \"bonded\"\n", "contacts = \"bonded\""},
      {"split", base + "[pulse]\nsampling = \"split\"\n", "sampling = \"split\""},
      {"hertz", base + "[contact]\nmodel = \"hertz\"\n", "sqrt(R_eff)"},
      {"seeds", "[packing]\nnz = 5\nseeds = [1, 2]\n", "one realisation"},
  };
  for (const Refusal& r : cases) {
    INFO(r.name);
    const fs::path c = write_case(dir, std::string(r.name) + ".toml", r.text);
    const CliResult res = run_cli("export-lammps " + c.string() + " -o " + (dir / r.name).string() + " -q", dir);
    CHECK(res.exit_code == 2);
    CHECK(res.err.find(r.says) != std::string::npos);
    if (std::string(r.name) != "seeds") CHECK(res.err.find("LAMMPS cannot take this pulse") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / r.name));
  }
  fs::remove_all(dir);
}

TEST_CASE("export-lammps: the deck holds numbers only, not the case's text", "[lammps][cli]") {
  const fs::path dir = fresh_test_dir("lammps-deck");
  const fs::path c = write_case(dir, "poly.toml", poly50);
  const CliResult res = run_cli("export-lammps " + c.string() + " -o " + (dir / "out").string() + " -q", dir);
  REQUIRE(res.exit_code == 0);
  const std::string deck = read_text(dir / "out" / "in.pulse");
  for (const char* s : {"handoff-test", "poly.toml", dir.c_str()}) CHECK(deck.find(s) == std::string::npos);
  CHECK(deck.find("pair_style gran/hooke 100000 0 0 0 0 0\n") != std::string::npos);
  CHECK(deck.find("units si\n") != std::string::npos);
  CHECK(deck.find("velocity source set 0 0 0.01 units box\n") != std::string::npos);
  CHECK(fs::exists(dir / "out" / "packing.data"));
  CHECK(fs::exists(dir / "out" / "handoff.json"));
  fs::remove_all(dir);
}

namespace {

/// A LAMMPS output in DIR for the deck exported there, from closed forms of
/// time: sigma_zz = 1e5 + 3e8 t - 2e12 t^2 + l [Pa], sigma_xz = -50 + 1e9 t,
/// u_z = u0_z + 4e3 t^3 [m], v_z = 1e-2 - 3e2 t [m/s], v_x = 0, u_x = u0_x,
/// kinetic 1e-9 + 5 t^2 [J]; the touching pairs fall by 2 at step 100 and
/// rise by 1 at step 300.  Degree <= 5: the 6-point interpolation is exact.
struct Synthetic {
  nlohmann::json hd;
  double dt = 0, area_h = 0;
  long steps = 0;
  int L = 0;
  static double szz(double t, int l) { return 1e5 + 3e8 * t - 2e12 * t * t + l; }
  static double sxz(double t) { return -50 + 1e9 * t; }
  static double uz(double t) { return 4e3 * t * t * t; }
  static double vz(double t) { return 1e-2 - 3e2 * t; }
  static double ke(double t) { return 1e-9 + 5 * t * t; }
  static long touching(long k) { return 4000 - (k >= 100 ? 2 : 0) + (k >= 300 ? 1 : 0); }

  explicit Synthetic(const fs::path& dir) {
    hd = nlohmann::json::parse(read_text(dir / "handoff.json"));
    dt = hd["dt_s"].get<double>();
    steps = hd["steps"].get<long>();
    L = hd["n_layers"].get<int>();
    area_h = hd["box_lx_m"].get<double>() * hd["box_ly_m"].get<double>() * hd["layer_spacing_m"].get<double>();
    std::ofstream lay(dir / "layers.txt"), en(dir / "energy.txt");
    lay << "# Chunk-averaged data for fix layers and group all\n# Timestep Number-of-chunks Total-count\n"
           "# Chunk Ncount c_stress[3] c_stress[5] c_disp[3] c_disp[1] vz vx\n";
    double total = 0;
    for (int l = 0; l < L; ++l) total += hd["layer_counts"][std::size_t(l)].get<double>();
    en << "# Time-averaged data for fix energy\n# TimeStep c_ke c_erot c_contacts\n";
    char b[400];
    for (long k = 0; k <= steps; ++k) {
      const double t = double(k) * dt;
      lay << k << " " << L << " " << total << "\n";
      for (int l = 0; l < L; ++l) {
        const double n = hd["layer_counts"][std::size_t(l)].get<double>();
        std::snprintf(b, sizeof b, "  %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", l + 1, n, -szz(t, l) * area_h,
                      -sxz(t) * area_h, n * uz(t), 0.0, n * vz(t), 0.0);
        lay << b;
      }
      std::snprintf(b, sizeof b, "%ld %.17g 0 %ld\n", k, ke(t), 2 * touching(k));
      en << b;
    }
  }
};

std::vector<std::string> lines_of(const fs::path& p) {
  std::vector<std::string> v;
  std::ifstream in(p);
  for (std::string s; std::getline(in, s);) v.push_back(s);
  return v;
}

void write_lines(const fs::path& p, const std::vector<std::string>& v, std::size_t n) {
  std::ofstream out(p);
  for (std::size_t i = 0; i < n && i < v.size(); ++i) out << v[i] << "\n";
}

}  // namespace

TEST_CASE("import-lammps: a synthetic output of closed forms, at the sample times",
          "[lammps][cli]") {
  const fs::path dir = fresh_test_dir("lammps-import");
  const fs::path c = write_case(dir, "poly.toml", poly50);
  const fs::path out = dir / "out";
  REQUIRE(run_cli("export-lammps " + c.string() + " -o " + out.string() + " -q", dir).exit_code == 0);
  const Synthetic syn(out);
  const CliResult res = run_cli("import-lammps " + out.string(), dir);
  INFO(res.err);
  REQUIRE(res.exit_code == 0);
  const PulseResult r = read_pulse_h5((out / "pulse.h5").string());
  REQUIRE(r.n_layers == syn.L);
  REQUIRE(r.n_samples == 201);  // 2e-4 s every 1e-6 s
  CHECK(r.dt == syn.dt);
  CHECK(r.steps == syn.steps);
  // dt does not divide 1e-6 s: most samples are interpolated, exactly for these polynomials
  for (std::size_t s = 0; s < r.n_samples; ++s) {
    const double t = double(s) * 1e-6;
    CHECK(r.time[s] == t);
    for (int l : {0, 1, 10, syn.L - 1}) {
      const double u0 = syn.hd["u0_z_m"][std::size_t(l)].get<double>();
      CHECK(r.at(r.sigma_zz, s, l) == Approx(Synthetic::szz(t, l)).epsilon(1e-12));
      CHECK(r.at(r.sigma_xz, s, l) == Approx(Synthetic::sxz(t)).epsilon(1e-12).margin(1e-9));
      CHECK(r.at(r.u_z, s, l) == Approx(u0 + Synthetic::uz(t)).epsilon(1e-12).margin(1e-20));
      CHECK(r.at(r.v_z, s, l) == Approx(Synthetic::vz(t)).epsilon(1e-12));
      CHECK(r.at(r.v_x, s, l) == 0.0);
    }
    CHECK(r.kinetic[s] == Approx(Synthetic::ke(t)).epsilon(1e-12));
    CHECK(std::isnan(r.potential[s]));
    CHECK(r.source_work[s] == 0.0);
  }
  for (int l = 0; l < syn.L; ++l) CHECK(r.sigma_zz_static[std::size_t(l)] == Approx(Synthetic::szz(0, l)).epsilon(1e-15));
  CHECK(r.contacts_initial == 4000);
  CHECK(r.contacts_final == 3999);
  long opened = 0, closed = 0;
  for (std::size_t s = 0; s < r.n_samples; ++s) opened += r.opened[s], closed += r.closed[s];
  CHECK(opened == 2);
  CHECK(closed == 1);
  CHECK(r.injected_energy == Synthetic::ke(0));
  const H5File f = H5File::open((out / "pulse.h5").string());
  CHECK(f.read_string_attribute("source") == "lammps");
  CHECK(f.read_string_attribute("case") == std::string(poly50));
  // a new export into the directory removes the earlier deck's LAMMPS output
  REQUIRE(run_cli("export-lammps " + c.string() + " -o " + out.string() + " -q", dir).exit_code == 0);
  CHECK_FALSE(fs::exists(out / "layers.txt"));
  CHECK_FALSE(fs::exists(out / "energy.txt"));
  CHECK(run_cli("import-lammps " + out.string(), dir).exit_code == 2);
  fs::remove_all(dir);
}

TEST_CASE("import-lammps: bad or truncated output refused with file and line, exit 2",
          "[lammps][cli]") {
  const fs::path dir = fresh_test_dir("lammps-bad");
  const fs::path c = write_case(dir, "poly.toml", poly50);
  const fs::path out = dir / "out";
  REQUIRE(run_cli("export-lammps " + c.string() + " -o " + out.string() + " -q", dir).exit_code == 0);
  const Synthetic syn(out);
  const std::vector<std::string> layers = lines_of(out / "layers.txt"), energy = lines_of(out / "energy.txt");
  const std::size_t block = std::size_t(syn.L) + 1;
  struct Bad {
    const char* what;
    std::string file;
    std::vector<std::string> text;
    std::size_t keep;
    std::string says;
  };
  std::vector<Bad> bad;
  // cut inside the frame of step 7: the last line read is 3 + 7 * block + 10
  bad.push_back({"cut in a frame", "layers.txt", layers, 3 + 7 * block + 10,
                 "layers.txt:" + std::to_string(3 + 7 * block + 10) + ": the file ends inside the frame of step 7"});
  bad.push_back({"whole frames missing", "layers.txt", layers, 3 + 100 * block, "the file ends after 100 frames"});
  std::vector<std::string> word = layers;
  word[3 + 5 * block + 4] = "4 16 -0.0082 abc 0 0 0 0";
  bad.push_back({"a word", "layers.txt", word, word.size(),
                 "layers.txt:" + std::to_string(3 + 5 * block + 5) + ": expected 8 numbers, found 3 in '4 16 -0.0082 abc"});
  std::vector<std::string> nan = layers;
  nan[3 + 2 * block + 1] = "1 16 nan 0 0 0 0 0";
  bad.push_back({"nan", "layers.txt", nan, nan.size(), "layers.txt:" + std::to_string(3 + 2 * block + 2) + ": a value is not a finite number"});
  std::vector<std::string> count = layers;
  count[3 + 9 * block + 3] = "3 15 0 0 0 0 0 0";  // a particle moved from layer 2 to layer 3
  count[3 + 9 * block + 4] = "4 17 0 0 0 0 0 0";
  bad.push_back({"a count", "layers.txt", count, count.size(),
                 "layers.txt:" + std::to_string(3 + 9 * block + 4) + ": layer 2 counts 15"});
  std::vector<std::string> gap = layers;
  gap[3 + 4 * block] = "5 " + std::to_string(syn.L) + " " + std::to_string(16 * syn.L);
  bad.push_back({"a step out of order", "layers.txt", gap, gap.size(),
                 "layers.txt:" + std::to_string(3 + 4 * block + 1) + ": time step 5 where step 4 was expected"});
  std::vector<std::string> sum = layers;
  sum[3 + 6 * block + 2] = "2 15 0 0 0 0 0 0";
  bad.push_back({"counts and total", "layers.txt", sum, sum.size(),
                 "layers.txt:" + std::to_string(3 + 6 * block + 1) + ": the chunk counts sum to " +
                     std::to_string(16 * syn.L - 1)});
  bad.push_back({"energy cut", "energy.txt", energy, 2 + 50, "energy.txt:52: the file ends after 50 lines"});
  for (const Bad& b : bad) {
    INFO(b.what);
    write_lines(out / b.file, b.text, b.keep);
    const CliResult res = run_cli("import-lammps " + out.string(), dir);
    CHECK(res.exit_code == 2);
    CHECK(res.err.find(b.says) != std::string::npos);
    INFO(res.err);
    CHECK_FALSE(fs::exists(out / "pulse.h5"));
    write_lines(out / b.file, b.file == "layers.txt" ? layers : energy, 1u << 30);
  }
  // a last line without its end of line: the output was cut while it was written
  {
    std::ofstream cut(out / "energy.txt");
    for (const std::string& s : energy) cut << s << (&s == &energy.back() ? "" : "\n");
  }
  const CliResult res = run_cli("import-lammps " + out.string(), dir);
  CHECK(res.exit_code == 2);
  CHECK(res.err.find("energy.txt:" + std::to_string(energy.size()) + ": the file ends inside this line") != std::string::npos);
  CHECK_FALSE(fs::exists(out / "pulse.h5"));
  fs::remove(out / "handoff.json");
  CHECK(run_cli("import-lammps " + out.string(), dir).exit_code == 2);
  fs::remove_all(dir);
}

namespace {

/// grainwave pulse CASE and export-lammps CASE + mpirun -np 2 lmp + import-lammps;
/// the two records, after `analyse` and `figures` ran on LAMMPS's.
std::pair<PulseResult, PulseResult> both_routes(const fs::path& dir, const std::string& case_text) {
  const fs::path c = write_case(dir, "case.toml", case_text);
  const CliResult own = run_cli("pulse " + c.string() + " -o " + (dir / "own").string() + " -q", dir);
  INFO(own.err);
  REQUIRE(own.exit_code == 0);
  const fs::path lmp = dir / "lammps";
  REQUIRE(run_cli("export-lammps " + c.string() + " -o " + lmp.string() + " -q", dir).exit_code == 0);
  const ProgramResult run = run_lammps(lmp);
  INFO(read_text(lmp / "mpirun.out"));
  REQUIRE(run.ok());
  const CliResult imp = run_cli("import-lammps " + lmp.string(), dir);
  INFO(imp.err);
  REQUIRE(imp.exit_code == 0);
  CHECK(run_cli("analyse " + lmp.string(), dir).exit_code == 0);
  CHECK(fs::exists(lmp / "analysis.h5"));
  if (program_available("gnuplot")) CHECK(run_cli("figures " + lmp.string(), dir).exit_code == 0);
  return {read_pulse_h5((dir / "own" / "pulse.h5").string()), read_pulse_h5((lmp / "pulse.h5").string())};
}

void compare_routes(const PulseResult& own, const PulseResult& lmp) {
  REQUIRE(own.n_layers == lmp.n_layers);
  CHECK(own.dt == lmp.dt);
  CHECK(own.steps == lmp.steps);
  CHECK(own.contacts_initial == lmp.contacts_initial);
  CHECK(own.injected_energy == Approx(lmp.injected_energy).epsilon(1e-12));
  for (int l = 0; l < own.n_layers; ++l)
    CHECK(lmp.sigma_zz_static[std::size_t(l)] == Approx(own.sigma_zz_static[std::size_t(l)]).epsilon(1e-11));
  const double d10 = wave_difference(own, lmp, &PulseResult::sigma_zz, 10);
  WARN("layer-10 sigma_zz, relative L2 difference of the wave (LAMMPS vs grainwave): " << d10);
  REQUIRE(d10 < 5e-3);   // the handoff's requirement
  CHECK(d10 < 1e-7);     // measured: 5e-10 (docs/lammps.md); the bound leaves room for other MPI layouts
  // the layers the wave has reached within the duration (beyond, the signal is round-off)
  for (int l : {1, 5, 15}) CHECK(wave_difference(own, lmp, &PulseResult::sigma_zz, l) < 1e-7);
  CHECK(wave_difference(own, lmp, &PulseResult::u_z, 10) < 1e-7);
  CHECK(wave_difference(own, lmp, &PulseResult::v_z, 10) < 1e-7);
}

}  // namespace

TEST_CASE("LAMMPS runs the exported deck of a Da = 2 delta_bar packing as grainwave does", "[lammps][cli]") {
  if (!lammps_available()) return;
  const fs::path dir = fresh_test_dir("lammps-run");
  const auto [own, lmp] = both_routes(dir, poly50);
  compare_routes(own, lmp);
  CHECK(own.clapping_contacts > 0);  // the comparison includes contacts that open and close
  fs::remove_all(dir);
}

TEST_CASE("LAMMPS runs the exported deck of a Hertz crystal (equal radii) as grainwave does", "[lammps][cli]") {
  if (!lammps_available()) return;
  const fs::path dir = fresh_test_dir("lammps-hertz");
  const auto [own, lmp] = both_routes(dir, "[packing]\nnx = 4\nny = 4\nnz = 30\n[contact]\nmodel = \"hertz\"\n"
                                           "[pulse]\nduration_s = 1.5e-4\n");
  compare_routes(own, lmp);
  fs::remove_all(dir);
}
