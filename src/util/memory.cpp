#include "grainwave/util/memory.hpp"

#include <cstdint>
#include <cstdlib>

#include <sys/mman.h>

namespace grainwave {

namespace {
constexpr std::size_t kHuge = std::size_t(2) << 20;
constexpr std::size_t kHugeFrom = std::size_t(1) << 20;
}  // namespace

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

}  // namespace grainwave
