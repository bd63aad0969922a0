#include "grainwave/util/process.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <stdexcept>

extern char** environ;

namespace grainwave {

namespace {

/// posix_spawn file actions, released on every path.
struct FileActions {
  posix_spawn_file_actions_t a;
  FileActions() { posix_spawn_file_actions_init(&a); }
  ~FileActions() { posix_spawn_file_actions_destroy(&a); }
};

}  // namespace

int spawn_program(const std::vector<std::string>& argv, const std::filesystem::path& cwd,
                  const std::filesystem::path& log) {
  if (argv.empty()) throw std::invalid_argument("run_program: empty argument vector");
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);

  FileActions fa;
  posix_spawn_file_actions_addopen(&fa.a, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  if (!log.empty()) {
    posix_spawn_file_actions_addopen(&fa.a, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa.a, STDOUT_FILENO, STDERR_FILENO);
  }
  if (!cwd.empty()) posix_spawn_file_actions_addchdir_np(&fa.a, cwd.c_str());

  pid_t pid = 0;
  if (posix_spawnp(&pid, args[0], &fa.a, nullptr, args.data(), environ) != 0) return -1;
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
  // posix_spawnp reports a failed exec (program not found, chdir failed) as exit 127.
  if (r.exit_code == 127) r.started = program_available(argv[0]) && r.started;
  return r;
}

bool program_available(const std::string& name) {
  if (name.find('/') != std::string::npos) return ::access(name.c_str(), X_OK) == 0;
  const char* path = std::getenv("PATH");
  std::string p = path ? path : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= p.size()) {
    const std::size_t end = std::min(p.find(':', start), p.size());
    const std::string dir = p.substr(start, end - start);
    const std::string candidate = (dir.empty() ? "." : dir) + "/" + name;
    if (::access(candidate.c_str(), X_OK) == 0) return true;
    start = end + 1;
  }
  return false;
}

}  // namespace grainwave
