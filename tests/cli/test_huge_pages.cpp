// Huge pages for malloc (util/memory.hpp restart_with_huge_pages): a stage
// on a packing of 10,000 particles or more runs again with
// glibc.malloc.hugetlb=1 where the kernel gives huge pages on request, says
// so in summary.json, and relaxes to the same bits as without; smaller
// packings and GRAINWAVE_HUGE_PAGES=0 run as started.
#include <catch2/catch.hpp>

#include "support/cli.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "grainwave/util/memory.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {

bool summary_says_huge(const fs::path& dir) {
  const auto j = nlohmann::json::parse(grainwave::test::read_text(dir / "summary.json"));
  return j.at("malloc_huge_pages").get<bool>();
}

}  // namespace

TEST_CASE("huge pages: large packings restart with them, small ones and GRAINWAVE_HUGE_PAGES=0 do not; same bits",
          "[cli]") {
  const fs::path root = fs::temp_directory_path() / ("gw-huge-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  // 10 x 10 x 98 mobile layers + 2 fixed: 10,000 particles, radii spread
  // so that the relaxation has work to do (25 Newton steps, by CG: ~1 s).
  std::ofstream(root / "large.toml") << "[packing]\nnx = 10\nny = 10\nnz = 98\nseed = 1\nradius_spread_overlaps = 2.0\n"
                                        "[relax]\nlinear_solver = \"cg\"\n";
  std::ofstream(root / "small.toml") << "[packing]\nnx = 4\nny = 4\nnz = 20\nseed = 1\n";
  // What the restart can do here: the test's own environment may already
  // name the tunable (then it stands), else the kernel's mode decides.
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  const bool user_set = tunables_with_huge_pages(tunables).empty();
  const bool expected = user_set ? malloc_huge_pages() : huge_pages_on_request();
  if (!expected) WARN("huge pages are not available to malloc here; only the absence of a restart is checked");

  const auto r1 = grainwave::test::run_cli("-q pack " + (root / "large.toml").string() + " -o " + (root / "on").string(), root);
  INFO(r1.err);
  REQUIRE(r1.exit_code == 0);
  CHECK(summary_says_huge(root / "on") == expected);

  ::setenv("GRAINWAVE_HUGE_PAGES", "0", 1);
  const auto r2 = grainwave::test::run_cli("-q pack " + (root / "large.toml").string() + " -o " + (root / "off").string(), root);
  ::unsetenv("GRAINWAVE_HUGE_PAGES");
  INFO(r2.err);
  REQUIRE(r2.exit_code == 0);
  CHECK(summary_says_huge(root / "off") == (user_set && malloc_huge_pages()));
  // The same relaxation, to the byte.
  CHECK(grainwave::test::read_text(root / "on" / "packing.data") == grainwave::test::read_text(root / "off" / "packing.data"));

  const auto r3 = grainwave::test::run_cli("-q pack " + (root / "small.toml").string() + " -o " + (root / "small").string(), root);
  INFO(r3.err);
  REQUIRE(r3.exit_code == 0);
  CHECK(summary_says_huge(root / "small") == (user_set && malloc_huge_pages()));
  fs::remove_all(root);
}
