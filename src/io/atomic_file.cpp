#include "grainwave/io/atomic_file.hpp"

#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <regex>
#include <stdexcept>
#include <string>
#include <system_error>

namespace fs = std::filesystem;

namespace grainwave {

namespace {

// The temporary files alive now, for the signal handler: a fixed table of
// C strings (no allocation or lock in the handler).  A slot holds a string
// owned by its TemporaryFile until that unregisters it.
constexpr int kSlots = 256;
std::array<std::atomic<const char*>, kSlots> live{};

int register_live(const char* path) {
  for (int i = 0; i < kSlots; ++i) {
    const char* expected = nullptr;
    if (live[std::size_t(i)].compare_exchange_strong(expected, path)) return i;
  }
  return -1;  // table full: the file is still removed by the destructor
}

void unregister_live(int slot) {
  if (slot >= 0) live[std::size_t(slot)].store(nullptr);
}

extern "C" void remove_live_and_reraise(int sig) {
  for (auto& p : live)
    if (const char* s = p.load()) ::unlink(s);
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

}  // namespace

fs::path temporary_path_for(const fs::path& path) {
  static std::atomic<unsigned long> counter{0};
  return fs::path(path.string() + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
}

void commit_temporary(const fs::path& tmp, const fs::path& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot move " + tmp.string() + " into place as " + path.string() + ": " + ec.message());
  }
}

TemporaryFile::TemporaryFile(const fs::path& final_path)
    : final_(final_path), tmp_(temporary_path_for(final_path)) {
  slot_ = register_live(tmp_.c_str());
}

TemporaryFile::~TemporaryFile() { discard(); }

void TemporaryFile::discard() {
  if (done_) return;
  done_ = true;
  unregister_live(slot_);
  std::error_code ec;
  fs::remove(tmp_, ec);
}

void TemporaryFile::commit() {
  if (done_) throw std::logic_error("TemporaryFile::commit: already committed or discarded");
  done_ = true;
  unregister_live(slot_);
  commit_temporary(tmp_, final_);
}

void write_file_atomically(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  TemporaryFile tmp(path);
  {
    std::ofstream out(tmp.path(), std::ios::binary);
    if (!out) throw std::runtime_error("cannot create " + tmp.path().string() + ": " + std::strerror(errno));
    write(out);
    out.close();
    if (!out) throw std::runtime_error("cannot write " + path.string() + " (disk full or I/O error?)");
  }
  tmp.commit();
}

void write_text_atomically(const fs::path& path, const std::string& text) {
  write_file_atomically(path, [&](std::ostream& out) { out << text; });
}

void install_interrupt_cleanup() {
  struct sigaction sa {};
  sa.sa_handler = remove_live_and_reraise;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &sa, nullptr);
}

std::size_t remove_stale_temporaries(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  static const std::regex name(R"(.+\.tmp-([0-9]+)-[0-9]+$)");
  std::size_t removed = 0;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file(ec)) continue;
    std::smatch m;
    const std::string file = e.path().filename().string();
    if (!std::regex_match(file, m, name)) continue;
    const long pid = std::stol(m[1].str());
    const bool dead = pid > 0 && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH;
    if (dead && fs::remove(e.path(), ec)) ++removed;
  }
  return removed;
}

}  // namespace grainwave
