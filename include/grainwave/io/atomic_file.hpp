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

}  // namespace grainwave
