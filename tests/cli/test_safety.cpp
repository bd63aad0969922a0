// A run into a directory whose name has spaces, quotes, ; and $() and
// non-ASCII letters, with markup in the case text and a case file whose name
// tries to reach gnuplot: figures and report are made, nothing is executed,
// the HTML shows the markup as text.
#include <catch2/catch.hpp>

#include "support/cli.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>

#include <filesystem>
#include <fstream>
#include <string>

#include "grainwave/util/process.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {
bool has_marker(const fs::path& dir) {
  for (auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().rfind("MARKER", 0) == 0) return true;
  return false;
}
}  // namespace

TEST_CASE("run into a hostile directory name: figures and report made, nothing executed, markup escaped",
          "[cli][safety]") {
  const fs::path root = fs::temp_directory_path() / ("gw-safety-" + std::to_string(::getpid()));
  fs::remove_all(root);
  const fs::path dir = root / "a b'c \"q\" ;touch MARKER1;# $(touch MARKER2) `touch MARKER3` Grün";
  fs::create_directories(dir);
  // The file stem becomes the case name, which titles every figure.
  const fs::path case_file = dir / "x'\x01set output 'MARKER4.png'; system('touch MARKER5') #.toml";
  std::ofstream(case_file) << "[case]\ndescription = \"<b>bold</b> & `code` <script>alert(1)</script>\"\n"
                              "[packing]\nnz = 20\nseed = 1\n[pulse]\nduration_s = 3e-4\n"
                              "[modes]\nkpm_moments = 128\nnev = 4\n";
  const fs::path out = dir / "out ;$(touch MARKER6)";
  const ProgramResult r = run_program({GRAINWAVE_CLI, "run", case_file.string(), "-o", out.string(), "-q"}, root,
                                      root / "log.txt");
  INFO(grainwave::test::read_text(root / "log.txt"));
  REQUIRE(r.ok());
  CHECK(fs::exists(out / "report.md"));
  CHECK(fs::exists(out / "summary.json"));
  CHECK(fs::exists(out / "figures" / "fig2_stress_and_spectrum.png"));
  CHECK(fs::exists(out / "figures" / "modes_dos.png"));
  CHECK_FALSE(has_marker(root));
  const std::string html = grainwave::test::read_text(out / "report.html");
  CHECK(html.find("&lt;b&gt;bold&lt;/b&gt; &amp; <code>code</code> &lt;script&gt;") != std::string::npos);
  CHECK(html.find("<script>") == std::string::npos);
  CHECK(html.find("<b>bold</b>") == std::string::npos);
  for (auto& e : fs::recursive_directory_iterator(out)) CHECK(e.path().string().find(".tmp-") == std::string::npos);
  fs::remove_all(root);
}

TEST_CASE("a pulse that fails still writes summary.json with completed = false and the reason", "[cli][safety]") {
  const fs::path root = fs::temp_directory_path() / ("gw-failed-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  std::ofstream(root / "fast.toml") << "[packing]\nnz = 20\nseed = 1\n[pulse]\nvelocity_m_s = 1000\nduration_s = 3e-4\n";
  const ProgramResult r = run_program({GRAINWAVE_CLI, "pulse", (root / "fast.toml").string(), "-o", (root / "out").string(), "-q"},
                                      root, root / "log.txt");
  CHECK(r.exit_code == 1);
  const std::string summary = grainwave::test::read_text(root / "out" / "summary.json");
  CHECK(summary.find("\"completed\": false") != std::string::npos);
  CHECK(summary.find("left their lattice cells") != std::string::npos);
  CHECK(summary.find("\"analysis\"") == std::string::npos);
  CHECK_FALSE(fs::exists(root / "out" / "analysis.h5"));
  fs::remove_all(root);
}

namespace {
/// Runs `argv` with a file-size limit (what a full disk looks like to a
/// program: writes beyond it fail with EFBIG, SIGXFSZ ignored).
ProgramResult run_with_file_size_limit(const std::vector<std::string>& argv, const fs::path& cwd,
                                       const fs::path& log, rlim_t bytes) {
  rlimit old{};
  ::getrlimit(RLIMIT_FSIZE, &old);
  const rlimit lim{bytes, old.rlim_max};
  auto previous = std::signal(SIGXFSZ, SIG_IGN);  // inherited through exec
  ::setrlimit(RLIMIT_FSIZE, &lim);                // inherited through fork
  const int pid = spawn_program(argv, cwd, log);
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, previous);
  return wait_program(pid);
}
}  // namespace

TEST_CASE("a full disk: an error naming the file, no temporary, no partial result", "[cli][safety]") {
  const fs::path root = fs::temp_directory_path() / ("gw-full-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  std::ofstream(root / "s.toml") << "[packing]\nnz = 10\nseed = 1\n[pulse]\nduration_s = 1e-3\n";
  // Sizes from a run without a limit: the first limit makes packing.h5 fail,
  // the second lets the packing's files through and makes pulse.h5 fail.
  REQUIRE(run_program({GRAINWAVE_CLI, "pulse", "s.toml", "-o", (root / "clean").string()}, root, root / "clean.log").ok());
  std::uintmax_t packing_files = 0;
  for (const char* f : {"packing.h5", "packing.data", "contacts.vtp"})
    if (fs::exists(root / "clean" / f)) packing_files = std::max(packing_files, fs::file_size(root / "clean" / f));
  const std::uintmax_t pulse_size = fs::file_size(root / "clean" / "pulse.h5");
  REQUIRE(pulse_size > packing_files);
  const rlim_t packing_fails = rlim_t(fs::file_size(root / "clean" / "packing.h5") / 2);
  const rlim_t pulse_fails = rlim_t((packing_files + pulse_size) / 2);
  for (const rlim_t limit : {packing_fails, pulse_fails}) {
    DYNAMIC_SECTION("file-size limit " << limit << " bytes") {
      const fs::path out = root / ("out-" + std::to_string(limit));
      const fs::path log = root / ("log-" + std::to_string(limit));
      const ProgramResult r =
          run_with_file_size_limit({GRAINWAVE_CLI, "pulse", "s.toml", "-o", out.string()}, root, log, limit);
      const std::string text = grainwave::test::read_text(log);
      INFO(text);
      CHECK(r.started);
      CHECK(r.signal == 0);  // no crash
      CHECK(r.exit_code == 1);
      CHECK(text.find("cannot write") != std::string::npos);
      CHECK(text.find(limit == packing_fails ? "packing.h5" : "pulse.h5") != std::string::npos);
      if (fs::exists(out))
        for (const auto& e : fs::recursive_directory_iterator(out)) {
          INFO(e.path());
          CHECK(e.path().filename().string().find(".tmp-") == std::string::npos);
          CHECK(e.path().filename() != "pulse.h5");  // the failed file and what follows it are absent
          CHECK(e.path().filename() != "summary.json");
          if (limit == packing_fails) CHECK(e.path().filename() != "packing.h5");
        }
    }
  }
  fs::remove_all(root);
}

TEST_CASE("analyse DIR of a LAMMPS case works from any working directory", "[cli][safety]") {
  const fs::path root = fs::temp_directory_path() / ("gw-analyse-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "elsewhere");
  fs::copy_file(fs::path(GRAINWAVE_SOURCE_DIR) / "tests/fuzz/data/valid.data", root / "p.data");
  std::ofstream(root / "l.toml") << "[packing]\nlammps_data = \"p.data\"\n[pulse]\nduration_s = 2e-4\n";
  REQUIRE(run_program({GRAINWAVE_CLI, "pulse", "l.toml", "-o", "out", "-q"}, root, root / "pulse.log").ok());
  // From another folder, where the case's relative lammps_data does not resolve:
  // the packing is stored in the result, the data file is not needed.
  const ProgramResult r = run_program({GRAINWAVE_CLI, "analyse", (root / "out").string()}, root / "elsewhere",
                                      root / "analyse.log");
  INFO(grainwave::test::read_text(root / "analyse.log"));
  CHECK(r.ok());
  fs::remove(root / "p.data");  // and not even where it was
  CHECK(run_program({GRAINWAVE_CLI, "analyse", "out"}, root, root / "analyse.log").ok());
  fs::remove_all(root);
}
