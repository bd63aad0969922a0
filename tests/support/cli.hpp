#pragma once
// Running the command-line program (GRAINWAVE_CLI, build/grainwave) from the
// tests: its exit code, standard output and standard error, each whole.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace grainwave::test {

struct CliResult {
  int exit_code = -1;
  std::string out, err;  ///< standard output, standard error
};

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// `GRAINWAVE_CLI args` (args as a shell would split them; no quoting is
/// needed for the paths the tests make), stdout and stderr kept apart in
/// scratch/cli.out and scratch/cli.err.
inline CliResult run_cli(const std::string& args, const std::filesystem::path& scratch) {
  const std::filesystem::path out = scratch / "cli.out", err = scratch / "cli.err";
  const std::string cmd =
      std::string(GRAINWAVE_CLI) + " " + args + " > " + out.string() + " 2> " + err.string() + " < /dev/null";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text(out), read_text(err)};
}

/// An empty directory grainwave-test-NAME under the system's temporary directory.
inline std::filesystem::path fresh_test_dir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("grainwave-test-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace grainwave::test
