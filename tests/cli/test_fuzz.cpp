// Every file of tests/fuzz through `check` and `pack`: the exit code and the
// message its first line asks for, nothing run, nothing left behind, no hang.
#include <catch2/catch.hpp>

#include "support/cli.hpp"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "grainwave/util/process.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {

struct Expectation {
  int code = 0;
  std::string text;
};

Expectation expectation(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  Expectation e;
  std::istringstream s(line);
  std::string hash, key;
  s >> hash >> key >> e.code;
  std::getline(s >> std::ws, e.text);
  REQUIRE(key == "expect:");
  return e;
}


bool has_marker(const fs::path& dir) {
  for (auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename() == "MARKER") return true;
  return false;
}

}  // namespace

TEST_CASE("hostile and broken inputs are refused with exit code 2 and a clear message", "[cli][safety][fuzz]") {
  const fs::path corpus = fs::path(GRAINWAVE_SOURCE_DIR) / "tests" / "fuzz";
  std::vector<fs::path> cases;
  for (auto& e : fs::directory_iterator(corpus))
    if (e.path().extension() == ".toml") cases.push_back(e.path());
  std::sort(cases.begin(), cases.end());
  REQUIRE(cases.size() >= 30);
  const fs::path scratch = fs::temp_directory_path() / ("gw-fuzz-" + std::to_string(::getpid()));
  fs::remove_all(scratch);
  fs::create_directories(scratch);
  fs::copy(corpus, scratch / "corpus", fs::copy_options::recursive);
  for (const fs::path& file : cases) {
    const Expectation want = expectation(file);
    const fs::path input = scratch / "corpus" / file.filename();
    for (const std::string verb : {"check", "pack"}) {
      const fs::path out = scratch / ("out-" + verb + "-" + file.stem().string());
      const fs::path log = scratch / "log.txt";
      fs::remove(log);
      std::vector<std::string> argv = {"timeout", "60", GRAINWAVE_CLI, verb, input.string()};
      if (verb == "pack") argv.insert(argv.end(), {"-o", out.string(), "-q"});
      const ProgramResult r = run_program(argv, scratch, log);
      const std::string msg = grainwave::test::read_text(log);
      INFO(verb << " " << file.filename().string() << " -> exit " << r.exit_code << " signal " << r.signal << "\n" << msg);
      CHECK(r.started);
      CHECK(r.exit_code != 124);  // timeout: a hang
      CHECK(r.exit_code == want.code);
      CHECK_FALSE(has_marker(scratch));
      if (want.code == 2) {
        CHECK(msg.find(want.text) != std::string::npos);
        CHECK((msg.find(file.filename().string()) != std::string::npos ||
               msg.find(".data") != std::string::npos || msg.find("data") != std::string::npos));
        CHECK((!fs::exists(out) || fs::is_empty(out)));
      }
    }
  }
  fs::remove_all(scratch);
}
