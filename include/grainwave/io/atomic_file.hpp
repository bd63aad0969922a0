#pragma once
// Every result file appears whole or not at all: it is written under a
// temporary name beside its final one (PATH.tmp-PID-N), checked, and renamed
// into place (rename is atomic within one file system).  A failed write
// removes the temporary file and throws std::runtime_error naming the path.
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>

namespace grainwave {

/// A fresh temporary name beside `path`: PATH.tmp-PID-N (N counts per process).
std::filesystem::path temporary_path_for(const std::filesystem::path& path);

/// Write `path` through `write(stream)`; the stream is checked after the
/// write and after closing.
void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

/// Write `text` to `path` atomically.
void write_text_atomically(const std::filesystem::path& path, const std::string& text);

/// Move a finished temporary file into place (removing it if that fails).
void commit_temporary(const std::filesystem::path& tmp, const std::filesystem::path& path);

/// A temporary file beside its final name, removed by the destructor unless
/// commit() moved it into place, and by SIGINT/SIGTERM/SIGHUP once
/// install_interrupt_cleanup() ran (a kill -9 cannot be caught: the next run
/// in the same directory removes what it left, see remove_stale_temporaries).
class TemporaryFile {
 public:
  explicit TemporaryFile(const std::filesystem::path& final_path);
  ~TemporaryFile();
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;
  const std::filesystem::path& path() const { return tmp_; }
  /// Rename into place; afterwards the destructor does nothing.
  void commit();
  /// Remove the temporary file now (idempotent).
  void discard();

 private:
  std::filesystem::path final_, tmp_;
  int slot_ = -1;
  bool done_ = false;
};

/// Remove the registered temporary files, then re-raise, on SIGINT, SIGTERM
/// and SIGHUP.  Called once by the command-line front end.
void install_interrupt_cleanup();

/// Remove `NAME.tmp-PID-N` files in `dir` (not recursive) whose process PID
/// no longer runs: what a killed run left.  Returns how many were removed.
std::size_t remove_stale_temporaries(const std::filesystem::path& dir);

}  // namespace grainwave
