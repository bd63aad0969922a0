// Resource estimates and refusals from the case alone (run/limits.hpp).
#include <catch2/catch.hpp>

#include <cstdlib>

#include "grainwave/contact/list.hpp"
#include "grainwave/contact/stiffness.hpp"
#include "grainwave/core/packing.hpp"
#include "grainwave/modes/shift_invert.hpp"
#include "grainwave/run/limits.hpp"
#include "support/cli.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <utility>
#include <vector>

using namespace grainwave;

namespace {
Case small_case() { return parse_case("[packing]\nnx = 4\nny = 4\nnz = 20\n", "small.toml"); }
}  // namespace

TEST_CASE("resource estimates scale as the arrays they bound", "[unit][limits][safety]") {
  Case c = small_case();
  const ResourceEstimate e = estimate_resources(c);
  CHECK(e.particles == 4 * 4 * 22);
  CHECK(e.dofs == 3 * 4 * 4 * 20);
  REQUIRE(e.peak() != nullptr);
  // The recorded signals grow linearly with the duration.
  auto pulse_bytes = [](const ResourceEstimate& r) {
    for (auto& s : r.stages)
      if (s.stage == "pulse") return s.bytes;
    return -1.0;
  };
  Case longer = c;
  longer.pulse.duration *= 100;
  const double grow = pulse_bytes(estimate_resources(longer)) - pulse_bytes(e);
  const double samples = std::floor(longer.pulse.duration / c.pulse.record_interval) -
                         std::floor(c.pulse.duration / c.pulse.record_interval);
  CHECK(grow > samples * 6 * 22 * 8.0);  // at least the six per-layer signals
  // A dense full spectrum costs n^2.
  Case full = c;
  full.modes.spectrum = "full";
  double dense = 0;
  for (auto& s : estimate_resources(full).stages)
    if (s.stage == "modes: full spectrum") dense = s.bytes;
  CHECK(dense >= e.dofs * e.dofs * 8.0);
  CHECK_NOTHROW(check_resources(c));
}

TEST_CASE("a case beyond the machine's memory is refused with the keys to lower", "[unit][limits][safety]") {
  Case c = small_case();
  c.packing.fcc.nx = c.packing.fcc.ny = 100000;
  try {
    check_resources(c);
    FAIL("not refused");
  } catch (const CaseError& e) {
    const std::string m = e.what();
    CHECK(m.find("small.toml") != std::string::npos);
    CHECK(m.find("nx") != std::string::npos);
    CHECK(m.find("GRAINWAVE_MEMORY_BYTES") != std::string::npos);
  }
  Case longrun = small_case();
  longrun.pulse.duration = 1e3;
  CHECK_THROWS_AS(check_resources(longrun), CaseError);
  Case many = small_case();
  many.packing.seeds.resize(100000);
  for (std::size_t i = 0; i < many.packing.seeds.size(); ++i) many.packing.seeds[i] = i + 1;
  CHECK_THROWS_WITH(check_resources(many), Catch::Contains("seeds"));
}

TEST_CASE("a LAMMPS packing is sized by its file, not by [packing] nx, ny, nz", "[unit][limits][safety]") {
  // valid.data: 4 x 4 particles per layer, nz = 4 mobile layers and two walls.
  Case c = small_case();
  c.packing.lammps_data = std::string(GRAINWAVE_SOURCE_DIR) + "/tests/fuzz/data/valid.data";
  c.packing.fcc.nx = c.packing.fcc.ny = 100000;  // would be refused as an FCC spec
  const ResourceEstimate e = estimate_resources(c);
  CHECK(e.particles == 96);
  CHECK(e.dofs == 3 * 16 * 4);
  CHECK_NOTHROW(check_resources(c));
}

TEST_CASE("check prints a memory and time estimate for every stage", "[cli][limits][solvers]") {
  namespace fs = std::filesystem;
  const fs::path dir = grainwave::test::fresh_test_dir("check-estimates");
  for (const std::string spectrum : {"kpm", "full"}) {
    const fs::path file = dir / ("case-" + spectrum + ".toml");
    {
      std::ofstream f(file);
      f << "[packing]\nnx = 4\nny = 4\nnz = 20\n[modes]\nspectrum = \"" << spectrum << "\"\n";
    }
    const grainwave::test::CliResult r = grainwave::test::run_cli("check " + file.string(), dir);
    INFO(r.out << r.err);
    REQUIRE(r.exit_code == 0);
    const std::string modes = spectrum == "full" ? "modes: full spectrum" : "modes: kpm";
    for (const std::string stage : {"relax", "pulse", modes.c_str(), "modes: window", "dispersion",
                                    "crosscheck (tables)", "crosscheck: all modes with vectors", "figures"}) {
      INFO(stage);
      const std::size_t at = r.out.find("    " + stage + " ");
      REQUIRE(at != std::string::npos);
      const std::string line = r.out.substr(at, r.out.find('\n', at) - at);
      const std::size_t mem = line.find("memory "), time = line.find("time ~");
      REQUIRE(mem != std::string::npos);
      REQUIRE(time != std::string::npos);
      const double bytes = std::strtod(line.c_str() + mem + 7, nullptr);
      const double seconds = std::strtod(line.c_str() + time + 6, nullptr);
      CHECK(std::isfinite(bytes));
      CHECK(bytes > 0);
      CHECK(std::isfinite(seconds));
      CHECK(seconds > 0);
      CHECK(line.find('(') != std::string::npos);  // the basis of the estimate
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("a full spectrum beyond the memory is refused by the estimate, with what to set instead",
          "[unit][limits][solvers]") {
  Case c = small_case();
  c.modes.spectrum = "full";
  c.packing.fcc.nx = c.packing.fcc.ny = 16;
  c.packing.fcc.nz = 100;  // 76,800 DOFs: 2 n^2 doubles = 94 GB at least
  try {
    check_resources(c);
    FAIL("not refused");
  } catch (const CaseError& e) {
    const std::string m = e.what();
    CHECK_THAT(m, Catch::Contains("modes: full spectrum") && Catch::Contains("GB") && Catch::Contains("kpm") &&
                      Catch::Contains("window") && Catch::Contains("small.toml"));
  }
  // The cross-check's dense stage counts only when asked for.
  Case small = small_case();
  small.packing.fcc.nx = small.packing.fcc.ny = 16;
  small.packing.fcc.nz = 100;
  CHECK_NOTHROW(check_resources(small));
  CHECK_THROWS_WITH(check_resources(small, true), Catch::Contains("crosscheck"));
}

TEST_CASE("the nested-dissection factor estimate bounds CHOLMOD's METIS fill of the column", "[unit][limits][solvers]") {
  // The unrelaxed column (its pattern is the contact network, which the
  // relaxation changes only by the few contacts that open), 3 DOFs per
  // particle; the estimate must bound the fill of METIS's ordering from
  // above and stay within 3x of it (it is fitted on 16 x 16 and 32 x 32).
  for (const auto& [nxy, nz] : std::vector<std::pair<int, int>>{{4, 40}, {8, 40}, {12, 12}, {16, 20}}) {
    FccSpec spec;
    spec.nx = spec.ny = nxy;
    spec.nz = nz;
    Packing p = make_fcc(spec);
    randomise_radii(p, 2e-6, 1);
    ContactList cl(0.05e-3);
    cl.build(p);
    const DofMap dofs = make_dof_map(p, false);
    const SparseMatrix K = assemble_stiffness(p, ContactLaw{}, cl, dofs);
    const FactorFill fill = symbolic_fill(K, Ordering::metis);
    Case c = small_case();
    c.packing.fcc = spec;
    const double estimate = nested_dissection_factor_entries(c);
    INFO(nxy << " x " << nxy << " x " << nz << ": estimate " << estimate << ", METIS fill " << fill.entries);
    CHECK(fill.entries > double(K.rows()));  // at least the diagonal
    CHECK(estimate >= fill.entries);
    CHECK(estimate <= 3.0 * fill.entries);
  }
}

TEST_CASE("the spectrum slicing is sized by its factor and refused before any work", "[unit][limits][safety]") {
  // 32 x 32 x 1000: the layer factor of the serial route alone, the packed
  // lower triangle of every layer's inverse (3072 DOFs per layer), is ~38 GB.
  Case c = parse_case("[packing]\nnx = 32\nny = 32\nnz = 1000\n[modes]\nnev = 0\nparticipation = \"slices\"\n"
                      "participation_modes_per_bin = 32\nparticipation_bin_stride = 2\n",
                      "wide.toml");
  const ResourceEstimate e = estimate_resources(c);
  const StageEstimate* slices = nullptr;
  for (const StageEstimate& s : e.stages) {
    CHECK(s.stage != "modes: window");  // nev = 0
    if (s.stage == "modes: participation (slices)") slices = &s;
  }
  REQUIRE(slices != nullptr);
  const double b = 3.0 * 32 * 32;
  CHECK(slices->bytes >= 1000 * b * (b + 1) / 2 * 8.0);
  CHECK(slices->seconds > 0.0);
  ::setenv("GRAINWAVE_MEMORY_BYTES", "2e10", 1);  // this machine's 24 GB, whatever the one running the test has
  try {
    check_resources(c);
    ::unsetenv("GRAINWAVE_MEMORY_BYTES");
    FAIL("not refused");
  } catch (const CaseError& err) {
    const std::string m = err.what();
    CHECK_THAT(m, Catch::Contains("wide.toml") && Catch::Contains("modes: participation (slices)") &&
                      Catch::Contains("participation = \"none\"") && Catch::Contains("nx, ny"));
  }
  ::unsetenv("GRAINWAVE_MEMORY_BYTES");
  // Without the slicing there is no such stage, and the case fits.
  Case none = c;
  none.modes.participation = "none";
  for (const StageEstimate& s : estimate_resources(none).stages) CHECK(s.stage != "modes: participation (slices)");
}
