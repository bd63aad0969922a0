// The case keys of the viewer files: [pulse] snapshot_interval_s (range, and
// the snapshot count and disk size refused before any work, also by the CLI
// with exit code 2 and nothing written) and [modes] write_matrices.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "grainwave/run/case.hpp"
#include "grainwave/run/limits.hpp"
#include "grainwave/util/process.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {

std::string refusal(const std::string& text, bool resources) {
  try {
    const Case c = parse_case(text, "snap.toml");
    if (resources) check_resources(c);
  } catch (const CaseError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("snapshot_interval_s and write_matrices: defaults, ranges, limits", "[unit][case]") {
  const Case d = parse_case("", "empty.toml");
  CHECK(d.pulse.snapshot_interval == 0.0);
  CHECK_FALSE(d.modes.write_matrices);
  CHECK(snapshot_count(d) == 0.0);
  const Case c = parse_case("[pulse]\nduration_s = 1e-3\nsnapshot_interval_s = 1e-4\n[modes]\nwrite_matrices = true\n",
                            "ok.toml");
  CHECK(c.pulse.snapshot_interval == 1e-4);
  CHECK(c.modes.write_matrices);
  CHECK(snapshot_count(c) == 11.0);
  CHECK(snapshot_disk_bytes(c) > 11.0 * 4 * 4 * 202 * 1000.0);

  for (const char* bad : {"-1e-6", "1e-7", "2e-3", "\"often\""}) {
    const std::string e = refusal(std::string("[pulse]\nduration_s = 1e-3\nsnapshot_interval_s = ") + bad + "\n", false);
    INFO(e);
    CHECK(has(e, "snap.toml:3"));
    CHECK(has(e, "snapshot_interval_s = "));
    CHECK(has(e, "record_interval_s, duration_s"));
  }
  CHECK(has(refusal("[modes]\nwrite_matrices = 1\n", false), "write_matrices"));
  // more than 100000 snapshots
  const std::string many = refusal("[packing]\nnz = 2\n[pulse]\nduration_s = 1e-3\nrecord_interval_s = 1e-9\n"
                                   "snapshot_interval_s = 1e-9\n", true);
  INFO(many);
  CHECK(has(many, "1000001 snapshots"));
  CHECK(has(many, "at most 100000"));
  // beyond the disk limit
  ::setenv("GRAINWAVE_DISK_BYTES", "1000000", 1);
  CHECK(disk_limit_bytes() == 1e6);
  const std::string disk = refusal("[pulse]\nduration_s = 1e-3\nsnapshot_interval_s = 1e-4\n", true);
  CHECK(has(disk, "on disk"));
  CHECK(has(disk, "raise snapshot_interval_s"));
  CHECK(refusal("[pulse]\nduration_s = 1e-3\n", true).empty());  // no snapshots: no disk needed
  ::unsetenv("GRAINWAVE_DISK_BYTES");
}

TEST_CASE("the CLI refuses snapshots beyond the disk limit with exit code 2, nothing written", "[unit][case][cli]") {
  const fs::path dir = fs::temp_directory_path() / ("grainwave-snapcase-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "case.toml") << "[packing]\nnz = 4\n[pulse]\nduration_s = 1e-4\nsnapshot_interval_s = 1e-6\n";
  ::setenv("GRAINWAVE_DISK_BYTES", "10000", 1);
  const ProgramResult r =
      run_program({GRAINWAVE_CLI, "pulse", (dir / "case.toml").string(), "-o", (dir / "out").string()}, {}, dir / "log");
  ::unsetenv("GRAINWAVE_DISK_BYTES");
  CHECK(r.exit_code == 2);
  CHECK_FALSE(fs::exists(dir / "out"));
  std::ifstream log(dir / "log");
  const std::string text((std::istreambuf_iterator<char>(log)), {});
  CHECK(has(text, "snapshot_interval_s"));
  fs::remove_all(dir);
}
