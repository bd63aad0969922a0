// Resource estimates and refusals from the case alone (run/limits.hpp).
#include <catch2/catch.hpp>

#include <cstdlib>

#include "grainwave/run/limits.hpp"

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
