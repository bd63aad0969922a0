#pragma once
// Running the command-line program (GRAINWAVE_CLI, build/grainwave) from the
// tests: its exit code, standard output and standard error, each whole.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <vector>

namespace grainwave::test {

struct CliResult {
  int exit_code = -1;
  std::string out, err;  ///< standard output, standard error
};

/// The whole content of the file at p (binary-safe on Linux), "" when it cannot be read.
inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// `GRAINWAVE_CLI args`, args split at spaces (no quoting: the paths the
/// tests make have none) into an argument vector, run without a shell;
/// stdout and stderr kept apart in scratch/cli.out and scratch/cli.err.
inline CliResult run_cli(const std::string& args, const std::filesystem::path& scratch) {
  const std::filesystem::path out = scratch / "cli.out", err = scratch / "cli.err";
  std::vector<std::string> argv{GRAINWAVE_CLI};
  std::istringstream words(args);
  for (std::string w; words >> w;) argv.push_back(w);
  std::vector<char*> c_argv;
  for (auto& a : argv) c_argv.push_back(a.data());
  c_argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int in = ::open("/dev/null", O_RDONLY);
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in < 0 || o < 0 || e < 0 || ::dup2(in, 0) < 0 || ::dup2(o, 1) < 0 || ::dup2(e, 2) < 0) ::_exit(127);
    ::execv(c_argv[0], c_argv.data());
    ::_exit(127);
  }
  int status = 0;
  if (pid < 0 || ::waitpid(pid, &status, 0) < 0) return {};
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text(out), read_text(err)};
}

/// An empty directory grainwave-test-PID-NAME under the system's temporary directory.
inline std::filesystem::path fresh_test_dir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("grainwave-test-" + std::to_string(::getpid()) + "-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace grainwave::test
