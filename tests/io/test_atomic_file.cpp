// Result files appear whole or not at all (io/atomic_file.hpp).
#include <catch2/catch.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "grainwave/io/atomic_file.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const char* name) {
  const fs::path d = fs::temp_directory_path() / (std::string(name) + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
std::size_t entries(const fs::path& d) {
  std::size_t n = 0;
  for ([[maybe_unused]] auto& e : fs::directory_iterator(d)) ++n;
  return n;
}
}  // namespace

TEST_CASE("an atomic write leaves the old file or the whole new one, and no temporary", "[unit][io][safety]") {
  const fs::path d = scratch("gw-atomic");
  const fs::path f = d / "out.txt";
  write_text_atomically(f, "first\n");
  CHECK(entries(d) == 1);
  CHECK_THROWS_AS(write_file_atomically(f, [](std::ostream& o) {
                    o << "partial";
                    throw std::runtime_error("failed half-way");
                  }),
                  std::runtime_error);
  std::ifstream in(f);
  std::string s;
  std::getline(in, s);
  CHECK(s == "first");
  CHECK(entries(d) == 1);  // the temporary of the failed write is gone
  {
    TemporaryFile t(d / "never.h5");
    std::ofstream(t.path()) << "x";
    CHECK(entries(d) == 2);
  }
  CHECK(entries(d) == 1);  // not committed: removed
  fs::remove_all(d);
}

TEST_CASE("temporaries of dead processes are removed, those of live ones kept", "[unit][io][safety]") {
  const fs::path d = scratch("gw-stale");
  // A PID that cannot run: above the kernel's pid_max (at most 2^22).
  std::ofstream(d / "modes.h5.tmp-99999999-0") << "left by a killed run";
  const fs::path mine = d / ("pulse.h5.tmp-" + std::to_string(::getpid()) + "-3");
  std::ofstream(mine) << "being written";
  std::ofstream(d / "summary.json") << "{}";
  CHECK(remove_stale_temporaries(d) == 1);
  CHECK(fs::exists(mine));
  CHECK(fs::exists(d / "summary.json"));
  CHECK_FALSE(fs::exists(d / "modes.h5.tmp-99999999-0"));
  fs::remove_all(d);
}
