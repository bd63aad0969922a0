// Case files: defaults, and every kind of bad input refused with file, key,
// value and what is allowed; the CLI exits non-zero and writes nothing.
#include <catch2/catch.hpp>
#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "grainwave/util/process.hpp"
#include "grainwave/run/case.hpp"
#include "support/case_error.hpp"
#include "support/cli.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("an empty case gives the paper's defaults", "[unit][case]") {
  const Case c = parse_case("", "empty.toml");
  CHECK(c.packing.fcc.nx == 4);
  CHECK(c.packing.fcc.nz == 200);
  CHECK(c.packing.fcc.radius == 1e-3);
  CHECK(c.packing.fcc.overlap == 1e-6);
  CHECK(c.contact.k == 1e5);
  CHECK(c.contact.normal == NormalModel::linear);
  CHECK(c.packing.radius_spread == 0.0);
  CHECK(c.relax.force_tolerance == 1e-10);
}

TEST_CASE("radius spread in overlaps or metres, friction ratio", "[unit][case]") {
  Case c = parse_case("[packing]\nradius_spread_overlaps = 2\nseeds = [1, 2, 3]\n[contact]\ntangential = true\n", "x.toml");
  CHECK(c.packing.radius_spread == 2e-6);
  CHECK(c.packing.seeds.size() == 3);
  CHECK(c.contact.k_t == 0.2 * c.contact.k);
  c = parse_case("[packing]\nradius_spread_m = 5e-7\n", "x.toml");
  CHECK(c.packing.radius_spread == 5e-7);
}

TEST_CASE("bad input is refused naming file, line, key, value and what is allowed", "[unit][case]") {
  struct Bad { const char* text; std::vector<const char*> parts; };
  const Bad cases[] = {
      {"[packing]\nradius_m = -1e-3\n", {"bad.toml:2", "radius_m", "-0.001", "[1e-9, 10] m"}},
      {"[packing]\nradius_spread_m = 2e-3\n", {"radius_spread_m", "at most 0.25 radius_m"}},
      {"[packing]\nradius_spread_overlaps = 1000\n", {"radius_spread_overlaps", "at most 0.25 radius_m"}},
      {"[packing]\noverlap_m = 1e-3\n", {"overlap_m", "at most 0.1 radius_m"}},
      {"[packing]\nnx = 2\n", {"bad.toml:2", "nx = 2", "[3,"}},
      {"[contact]\nmodel = \"hooke\"\n", {"model = \"hooke\"", "allowed: linear, hertz"}},
      {"[packing]\nnx = 4.5\n", {"nx", "must be an integer"}},
      {"[packing]\nradius = 1e-3\n", {"unknown key 'radius'", "radius_m"}},
      {"[pakcing]\nnx = 4\n", {"unknown section [pakcing]"}},
      {"[contact]\ntangential = \"yes\"\n", {"tangential", "true or false"}},
      {"[relax]\nmethod = \"newton\"\n[contact]\ntangential = true\n", {"method", "fire"}},
      {"[packing\n", {"bad.toml:1", "syntax"}},
      {"[packing]\noverlap_m = 0\n", {"overlap_m", "> 0 m"}},
      {"[contact]\nk_N_m = 1e300\n", {"k_N_m", "[1e-6, 1e12] N/m"}},
      {"[packing]\nseeds = [1, 2, 1]\n", {"seeds", "seed 1 is listed twice"}},
      {"[case]\nname = \"a;touch x;#\"\n", {"name", "letters, digits"}},
  };
  for (const auto& b : cases) {
    const std::string msg = test::case_error_of(b.text);
    INFO("case text: " << b.text << "\nmessage: " << msg);
    REQUIRE(!msg.empty());
    for (auto part : b.parts) CHECK(contains(msg, part));
  }
}

TEST_CASE("the CLI refuses a bad case before any work: exit code 2, nothing written", "[unit][case][cli]") {
  const fs::path dir = fs::temp_directory_path() / ("grainwave-test-badcase-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path bad = dir / "bad.toml";
  std::ofstream(bad) << "[packing]\nnx = 1\n";
  const fs::path out = dir / "out";
  CHECK(grainwave::run_program({GRAINWAVE_CLI, "pack", bad.string(), "-o", out.string()}, {}, dir / "log").exit_code == 2);
  CHECK(!fs::exists(out));
  std::ifstream log(dir / "log");
  const std::string text((std::istreambuf_iterator<char>(log)), {});
  CHECK(contains(text, "bad.toml:2"));
  CHECK(contains(text, "nx = 1"));
  // `check` on a good case succeeds.
  CHECK(grainwave::run_program({GRAINWAVE_CLI, "check", std::string(GRAINWAVE_SOURCE_DIR) + "/cases/default.toml"}, {},
                               dir / "check.log")
            .ok());
  fs::remove_all(dir);
}

TEST_CASE("every case in cases/ is valid", "[unit][case]") {
  int n = 0;
  for (auto& e : fs::recursive_directory_iterator(fs::path(GRAINWAVE_SOURCE_DIR) / "cases")) {
    if (e.path().extension() != ".toml") continue;
    INFO(e.path());
#ifdef GRAINWAVE_MPIEXEC
    CHECK_NOTHROW(load_case(e.path().string()));
#else
    // Without MPI a case of the distributed route is refused, and says why.
    const std::string text = test::read_text(e.path());
    if (text.rfind("solver = \"slepc\"", 0) == 0 || text.find("\nsolver = \"slepc\"") != std::string::npos)
      CHECK_THROWS_WITH(load_case(e.path().string()), Catch::Contains("built without MPI"));
    else
      CHECK_NOTHROW(load_case(e.path().string()));
#endif
    ++n;
  }
  CHECK(n >= 8);
}

TEST_CASE("the report's tolerances are settable per quantity", "[unit][case]") {
  const Case d = parse_case("[case]\npaper_band_edge_khz = 8\n", "t.toml");
  CHECK(d.paper.band_edge_hz.value == 8e3);
  CHECK(d.paper.band_edge_hz.tolerance == 0.3);
  CHECK(d.paper.coordination.tolerance == 0.01);
  const Case c = parse_case("[case]\npaper_band_edge_khz = 8\npaper_band_edge_khz_tolerance = 0.5\n"
                            "paper_coordination_tolerance = 0.02\n", "t.toml");
  CHECK(c.paper.band_edge_hz.tolerance == 0.5);
  CHECK(c.paper.coordination.tolerance == 0.02);
  CHECK(c.paper.wave_speed_m_s.tolerance == 0.05);
  const std::string e = test::case_error_of("[case]\npaper_wave_speed_m_s_tolerance = -1\n");
  CHECK(contains(e, "bad.toml:2"));
  CHECK(contains(e, "paper_wave_speed_m_s_tolerance = -1"));
  CHECK(contains(e, "relative tolerance"));
}

TEST_CASE("a window solver that would compute every mode is refused with the KPM spectrum", "[unit][case]") {
  const std::string e = test::case_error_of("[modes]\nspectrum = \"kpm\"\nsolver = \"dense\"\n");
  CHECK(contains(e, "bad.toml:3"));
  CHECK(contains(e, "solver = \"dense\""));
  CHECK(contains(e, "spectrum = \"full\""));
  CHECK(test::case_error_of("[modes]\nspectrum = \"full\"\nsolver = \"dense\"\n").empty());
  CHECK(test::case_error_of("[modes]\nsolver = \"block\"\n").empty());
}

TEST_CASE("pulse contacts and sampling keys", "[unit][case]") {
  const Case d = parse_case("", "t.toml");
  CHECK(d.pulse.unilateral);
  CHECK(d.pulse.sampling == Sampling::interpolate);
  const Case b = parse_case("[pulse]\ncontacts = \"bonded\"\nsampling = \"split\"\n", "t.toml");
  CHECK_FALSE(b.pulse.unilateral);
  CHECK(b.pulse.sampling == Sampling::split);
  const std::string e = test::case_error_of("[contact]\nmodel = \"hertz\"\n[pulse]\ncontacts = \"bonded\"\n");
  CHECK(contains(e, "bad.toml:4"));
  CHECK(contains(e, "Hertz"));
  CHECK(contains(test::case_error_of("[pulse]\ncontacts = \"glued\"\n"), "unilateral"));
}

TEST_CASE("every enum of the case file round-trips through its name, spelt as its owner writes it", "[unit][case][enum_names]") {
  for (auto v : {NormalModel::linear, NormalModel::hertz}) {
    CHECK(parse<NormalModel>(name(v)) == v);
    CHECK(name(v) == to_string(v));
  }
  for (auto v : {RelaxMethod::automatic, RelaxMethod::newton, RelaxMethod::fire}) {
    CHECK(parse<RelaxMethod>(name(v)) == v);
    CHECK(name(v) == to_string(v));
  }
  for (auto v : {SourceKind::velocity_pulse, SourceKind::tone_burst}) {
    CHECK(parse<SourceKind>(name(v)) == v);
    CHECK(name(v) == to_string(v));
  }
  for (auto v : {Sampling::interpolate, Sampling::split}) CHECK(parse<Sampling>(name(v)) == v);
  for (auto v : {Window::hann, Window::none}) {
    CHECK(parse<Window>(name(v)) == v);
    CHECK(name(v) == to_string(v));
  }
  for (auto v : {Baseline::given, Baseline::none, Baseline::first_sample, Baseline::time_mean}) {
    CHECK(parse<Baseline>(name(v)) == v);
    CHECK(name(v) == to_string(v));
  }
  for (auto v : {SpaceTransform::sine, SpaceTransform::fft, SpaceTransform::zero_pad}) {
    CHECK(parse<SpaceTransform>(name(v)) == v);
    CHECK(name(v) == to_string(v));
  }
  for (auto v : {Quantity::sigma_zz, Quantity::sigma_xz, Quantity::u_z, Quantity::u_x, Quantity::v_z, Quantity::v_x}) {
    CHECK(parse<Quantity>(name(v)) == v);
    CHECK(name(v) == to_string(v));
  }
  CHECK(name(Baseline::given) == "static");
}

TEST_CASE("enum keys: the value read, the default, and the table's allowed list in the error", "[unit][case][enum_names]") {
  const Case d = parse_case("", "t.toml");
  CHECK(d.analysis.baseline == Baseline::given);
  CHECK(d.analysis.quantity == Quantity::sigma_zz);
  CHECK(d.relax.method == RelaxMethod::automatic);
  const Case s = parse_case("[pulse]\npolarisation = \"S\"\nsource = \"tone\"\n"
                            "[analysis]\nbaseline = \"time_mean\"\nspace_transform = \"zero_pad\"\nwindow = \"none\"\n",
                            "t.toml");
  CHECK(s.pulse.source.polarisation == Polarisation::S);
  CHECK(s.pulse.source.kind == SourceKind::tone_burst);
  CHECK(s.analysis.quantity == Quantity::sigma_xz);  // the S default
  CHECK(s.analysis.baseline == Baseline::time_mean);
  CHECK(s.analysis.space == SpaceTransform::zero_pad);
  CHECK(s.analysis.window == Window::none);
  const std::string e = test::case_error_of("[analysis]\nbaseline = \"given\"\n");
  CHECK(contains(e, "bad.toml:2"));
  CHECK(contains(e, "[analysis] baseline = \"given\""));
  CHECK(contains(e, "allowed: " + allowed_names<Baseline>()));
  CHECK(contains(e, "allowed: static, none, first_sample, time_mean"));
  CHECK(contains(test::case_error_of("[pulse]\npolarisation = \"p\"\n"), "allowed: P, S"));
  CHECK(contains(test::case_error_of("[relax]\nmethod = 3\n"), "must be a string"));
}
