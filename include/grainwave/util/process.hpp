#pragma once
// External programs (gnuplot) are run with an argument vector, never through
// a shell: no string from a case, a path or the data is ever parsed as a
// command line.
#include <filesystem>
#include <string>
#include <vector>

namespace grainwave {

struct ProgramResult {
  bool started = false;  ///< false: the program was not found or could not be started
  int exit_code = -1;    ///< exit status when it exited normally, else -1
  int signal = 0;        ///< the signal that ended it, else 0
  bool ok() const { return started && exit_code == 0; }
};

/// Run argv[0] (looked up in PATH when it has no '/') with the arguments
/// argv[1..], in the working directory `cwd` (empty: the current one), with
/// standard input from /dev/null, and wait for it.  Standard output and error
/// go to `log` when it is not empty (appended), else to the caller's.  The
/// program is killed (SIGKILL) when the calling process dies, so no child of a
/// killed run goes on writing into its directory.
ProgramResult run_program(const std::vector<std::string>& argv, const std::filesystem::path& cwd = {},
                          const std::filesystem::path& log = {});

/// Start a program like run_program without waiting: its process id, or -1
/// when it could not be started.  wait_program(pid) collects it.
int spawn_program(const std::vector<std::string>& argv, const std::filesystem::path& cwd = {},
                  const std::filesystem::path& log = {});

/// Wait for a process started by spawn_program and report how it ended.
ProgramResult wait_program(int pid);

/// True when `name` is an executable file in one of PATH's folders.
bool program_available(const std::string& name);

}  // namespace grainwave
