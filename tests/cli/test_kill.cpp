// kill -9 at pseudo-random moments of `grainwave run`, then a re-run into the
// same directory: it completes, leaves no temporary file, and every result
// file is whole (opens, its datasets read, the same size as a clean run's).
#include <catch2/catch.hpp>

#include "support/cli.hpp"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <thread>

#include "grainwave/io/h5.hpp"
#include "grainwave/util/process.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> run_args(const fs::path& case_file, const fs::path& out) {
  return {GRAINWAVE_CLI, "run", case_file.string(), "-o", out.string(), "-q"};
}

/// Relative path -> size of every HDF5 file under `dir`.
std::map<std::string, std::uintmax_t> h5_sizes(const fs::path& dir) {
  std::map<std::string, std::uintmax_t> sizes;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".h5")
      sizes[fs::relative(e.path(), dir).string()] = e.file_size();
  return sizes;
}

std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> found;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) found.push_back(e.path().string());
  return found;
}
}  // namespace

TEST_CASE("kill -9 at 10 moments of a run, then a re-run: complete, no temporaries, whole HDF5 files",
          "[cli][safety][kill]") {
  const fs::path root = fs::temp_directory_path() / ("gw-kill-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  const fs::path case_file = root / "small.toml";
  std::ofstream(case_file) << "[packing]\nnz = 20\nseed = 1\n[pulse]\nduration_s = 3e-4\n"
                              "[modes]\nkpm_moments = 128\nnev = 4\n";

  // A clean run: its duration bounds the kill moments, its files are the reference.
  const auto t0 = std::chrono::steady_clock::now();
  const ProgramResult clean = run_program(run_args(case_file, root / "clean"), root, root / "clean.log");
  const double duration = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  INFO(grainwave::test::read_text(root / "clean.log"));
  REQUIRE(clean.ok());
  const auto reference = h5_sizes(root / "clean");
  REQUIRE(reference.size() >= 4);  // packing, modes, pulse, analysis

  std::mt19937_64 rng(20261216);
  std::uniform_real_distribution<double> moment(0.0, duration);
  for (int k = 0; k < 10; ++k) {
    const double at = moment(rng);
    const fs::path out = root / ("killed-" + std::to_string(k));
    const int pid = spawn_program(run_args(case_file, out), root, root / "killed.log");
    REQUIRE(pid > 0);
    std::this_thread::sleep_for(std::chrono::duration<double>(at));
    ::kill(pid, SIGKILL);
    const ProgramResult killed = wait_program(pid);
    INFO("killed at " << at << " s of " << duration << " s (" << (killed.signal ? "killed" : "had finished") << ")");

    const ProgramResult again = run_program(run_args(case_file, out), root, root / "rerun.log");
    INFO(grainwave::test::read_text(root / "rerun.log"));
    REQUIRE(again.ok());
    CHECK(temporaries(out).empty());
    CHECK(h5_sizes(out) == reference);
    for (const auto& [name, size] : h5_sizes(out)) {
      INFO(name);
      CHECK_NOTHROW(H5File::open((out / name).string()));
    }
    const auto packing = H5File::open((out / "packing.h5").string());
    CHECK(packing.read_doubles("packing/u").size() ==
          H5File::open((root / "clean" / "packing.h5").string()).read_doubles("packing/u").size());
    const auto pulse = H5File::open((out / "pulse.h5").string());
    CHECK(pulse.read_doubles("u_z") == H5File::open((root / "clean" / "pulse.h5").string()).read_doubles("u_z"));
    fs::remove(root / "rerun.log");
  }
  fs::remove_all(root);
}

namespace {
/// True while process `pid` exists and is not a zombie.
bool running(int pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  const auto close = line.rfind(')');
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] != 'Z';
}
}  // namespace

TEST_CASE("kill -9 while a figure is drawn: the drawing program dies too, a re-run leaves no temporaries",
          "[cli][safety][kill]") {
  const fs::path root = fs::temp_directory_path() / ("gw-kill-fig-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "bin");
  const fs::path case_file = root / "small.toml";
  std::ofstream(case_file) << "[packing]\nnz = 10\nseed = 1\n[pulse]\nduration_s = 2e-4\n";
  const fs::path out = root / "out";
  REQUIRE(run_program({GRAINWAVE_CLI, "pulse", case_file.string(), "-o", out.string(), "-q"}, root,
                      root / "pulse.log").ok());
  // A stand-in for gnuplot that records its process id and never finishes,
  // first on the PATH for the `figures` run below.
  const fs::path pid_file = root / "plotter.pid";
  {
    std::ofstream fake(root / "bin" / "gnuplot");
    fake << "#!/bin/sh\necho $$ > " << pid_file.string() << "\nexec sleep 60\n";
  }
  fs::permissions(root / "bin" / "gnuplot", fs::perms::owner_all);
  const std::string old_path = std::getenv("PATH") ? std::getenv("PATH") : "";
  ::setenv("PATH", ((root / "bin").string() + ":" + old_path).c_str(), 1);
  const int pid = spawn_program({GRAINWAVE_CLI, "figures", out.string()}, root, root / "figures.log");
  ::setenv("PATH", old_path.c_str(), 1);
  REQUIRE(pid > 0);
  int plotter = 0;
  for (int i = 0; i < 300 && plotter == 0; ++i) {  // up to 30 s for the first figure to start
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::ifstream(pid_file) >> plotter;
  }
  REQUIRE(plotter > 0);
  REQUIRE(running(plotter));
  ::kill(pid, SIGKILL);
  wait_program(pid);
  bool gone = false;
  for (int i = 0; i < 50 && !gone; ++i) {  // the kernel kills it with its parent; allow 5 s to be reaped
    gone = !running(plotter);
    if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (!gone) ::kill(plotter, SIGKILL);
  CHECK(gone);
  // The real gnuplot again: a complete re-run, no temporary left anywhere.
  const ProgramResult again = run_program({GRAINWAVE_CLI, "figures", out.string()}, root, root / "again.log");
  INFO(grainwave::test::read_text(root / "again.log"));
  REQUIRE(again.ok());
  CHECK(temporaries(out).empty());
  for (const auto& e : fs::directory_iterator(out / "figures"))
    if (e.path().extension() == ".png") CHECK(e.file_size() > 1000);
  fs::remove_all(root);
}
