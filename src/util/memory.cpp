#include "grainwave/util/memory.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>

#include <fcntl.h>
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

namespace grainwave {

namespace {
constexpr std::size_t kHuge = std::size_t(2) << 20;
constexpr std::size_t kHugeFrom = std::size_t(1) << 20;
/// The value in kB of the line "KEY:   N kB" of /proc/self/status, in bytes.
std::size_t status_bytes(const std::string& key) {
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);)
    if (line.compare(0, key.size(), key) == 0 && line.size() > key.size() && line[key.size()] == ':')
      return std::size_t(std::strtoull(line.c_str() + key.size() + 1, nullptr, 10)) * 1024;
  return 0;
}
}  // namespace

std::size_t resident_bytes() { return status_bytes("VmRSS"); }

std::size_t peak_resident_bytes() { return status_bytes("VmHWM"); }

bool reset_peak_resident() {
  malloc_trim(0);
  // A request to the kernel, not a file of results (those go through src/io).
  const int fd = ::open("/proc/self/clear_refs", O_WRONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::write(fd, "5", 1) == 1;
  ::close(fd);
  return ok;
}

void advise_huge(void* p, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  const std::uintptr_t a = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) / kHuge * kHuge;
  const std::uintptr_t e = (reinterpret_cast<std::uintptr_t>(p) + bytes) / kHuge * kHuge;
  if (e > a) madvise(reinterpret_cast<void*>(a), e - a, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

void* allocate_huge(std::size_t bytes) {
  if (bytes < kHugeFrom) return ::operator new(bytes);
  const std::size_t size = (bytes + kHuge - 1) / kHuge * kHuge;  // aligned_alloc wants a multiple
  void* p = std::aligned_alloc(kHuge, size);
  if (!p) throw std::bad_alloc();
  advise_huge(p, size);
  return p;
}

void release_huge(void* p, std::size_t bytes) noexcept {
  if (bytes < kHugeFrom) ::operator delete(p);
  else std::free(p);
}

namespace {
constexpr const char* kHugeTunable = "glibc.malloc.hugetlb";

/// The value of glibc.malloc.hugetlb in a GLIBC_TUNABLES text (name=value
/// pairs separated by colons), nullopt when it is not named.
std::optional<std::string> hugetlb_value(const std::string& tunables) {
  const std::string name = std::string(kHugeTunable) + "=";
  for (std::size_t at = 0; at <= tunables.size();) {
    const std::size_t end = std::min(tunables.find(':', at), tunables.size());
    if (tunables.compare(at, name.size(), name) == 0 && end - at >= name.size())
      return tunables.substr(at + name.size(), end - at - name.size());
    at = end + 1;
  }
  return std::nullopt;
}
}  // namespace

std::string tunables_with_huge_pages(const char* current) {
  const std::string now = current ? current : "";
  if (hugetlb_value(now)) return "";
  return now.empty() ? std::string(kHugeTunable) + "=1" : now + ":" + kHugeTunable + "=1";
}

bool huge_pages_on_request() {
  std::ifstream f("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  std::getline(f, modes);
  return modes.find("[madvise]") != std::string::npos;
}

bool malloc_huge_pages() {
  const char* t = std::getenv("GLIBC_TUNABLES");
  return t && hugetlb_value(t) == "1";
}

void restart_with_huge_pages(char** argv) {
  const char* opt = std::getenv("GRAINWAVE_HUGE_PAGES");
  if (opt && std::strcmp(opt, "0") == 0) return;
  const std::string tunables = tunables_with_huge_pages(std::getenv("GLIBC_TUNABLES"));
  if (tunables.empty() || !huge_pages_on_request()) return;
  const char* before = std::getenv("GLIBC_TUNABLES");
  const std::string saved = before ? before : "";
  if (::setenv("GLIBC_TUNABLES", tunables.c_str(), 1) != 0) return;
  ::execv("/proc/self/exe", argv);
  // The exec failed: go on as started, with the environment as it was.
  if (before) ::setenv("GLIBC_TUNABLES", saved.c_str(), 1);
  else ::unsetenv("GLIBC_TUNABLES");
}

}  // namespace grainwave
