#include "grainwave/util/process.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <stdexcept>

extern char** environ;

namespace grainwave {

namespace {

/// argv[0] as a path: itself when it holds a '/', else the first executable
/// PATH/NAME; empty when there is none.
std::string find_program(const std::string& name) {
  if (name.find('/') != std::string::npos)  // absolute, so a change of directory does not move it
    return ::access(name.c_str(), X_OK) == 0 ? std::filesystem::absolute(name).string() : std::string();
  const char* path = std::getenv("PATH");
  const std::string p = path ? path : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= p.size()) {
    const std::size_t end = std::min(p.find(':', start), p.size());
    const std::string dir = p.substr(start, end - start);
    const std::string candidate = (dir.empty() ? "." : dir) + "/" + name;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    start = end + 1;
  }
  return {};
}

}  // namespace

int spawn_program(const std::vector<std::string>& argv, const std::filesystem::path& cwd,
                  const std::filesystem::path& log) {
  if (argv.empty()) throw std::invalid_argument("run_program: empty argument vector");
  const std::string program = find_program(argv[0]);
  if (program.empty()) return -1;
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const char* log_path = log.empty() ? nullptr : log.c_str();
  const char* dir = cwd.empty() ? nullptr : cwd.c_str();

  // fork + exec rather than posix_spawn, for one call posix_spawn lacks: the
  // child asks the kernel to kill it when its parent dies (PR_SET_PDEATHSIG),
  // so a program drawing a figure never outlives a killed grainwave.  Between
  // fork and exec only async-signal-safe calls (the parent may run threads).
  const pid_t parent = ::getpid();
  const long open_max = ::sysconf(_SC_OPEN_MAX);  // before fork: sysconf is not async-signal-safe
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);  // the parent died before prctl
    const int in = ::open("/dev/null", O_RDONLY);
    if (in < 0 || ::dup2(in, STDIN_FILENO) < 0) ::_exit(127);
    if (log_path) {
      const int fd = ::open(log_path, O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd < 0 || ::dup2(fd, STDOUT_FILENO) < 0 || ::dup2(fd, STDERR_FILENO) < 0) ::_exit(127);
    }
    if (dir && ::chdir(dir) != 0) ::_exit(127);
    // No other descriptor of the parent goes to the program: another thread
    // may hold a file open at the fork (an HDF5 file being written), and a
    // copy of it in the child would keep its lock (flock) after the parent
    // closes it, so that reading the file back fails while the program runs.
    if (::close_range(3, ~0U, 0) != 0)
      for (long fd = 3; fd < (open_max > 0 ? open_max : 1024); ++fd) ::close(int(fd));
    ::execve(program.c_str(), args.data(), environ);
    ::_exit(127);
  }
  return int(pid);
}

ProgramResult wait_program(int pid) {
  ProgramResult r;
  if (pid <= 0) return r;
  r.started = true;
  int status = 0;
  while (waitpid(pid_t(pid), &status, 0) < 0)
    if (errno != EINTR) return r;
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  return r;
}

ProgramResult run_program(const std::vector<std::string>& argv, const std::filesystem::path& cwd,
                          const std::filesystem::path& log) {
  ProgramResult r = wait_program(spawn_program(argv, cwd, log));
  // A failed exec in the child (chdir failed, not executable) is exit 127.
  if (r.exit_code == 127) r.started = program_available(argv[0]) && r.started;
  return r;
}

bool program_available(const std::string& name) { return !find_program(name).empty(); }

}  // namespace grainwave
