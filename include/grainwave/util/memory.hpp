#pragma once
#include <cstddef>
#include <new>
#include <string>
#include <vector>

namespace grainwave {

/// Resident memory of this process in bytes (VmRSS of /proc/self/status); 0
/// where unknown.
std::size_t resident_bytes();
/// The peak resident memory in bytes (VmHWM): since the process started or
/// since the last successful reset_peak_resident(); 0 where unknown.
std::size_t peak_resident_bytes();
/// Returns the heap's free memory to the kernel (malloc_trim), then
/// resets the peak to the current resident size (writes "5" to
/// /proc/self/clear_refs), so that the next peak_resident_bytes() is the
/// peak of what ran in between.  False where the kernel refuses the reset;
/// the peak is then the one since the process started.
bool reset_peak_resident();

/// Ask the kernel to back the 2 MB-aligned interior of [p, p + bytes) with
/// transparent huge pages, before it is first written.  On a virtual machine
/// the first touch of a 4 KB page can be expensive (docs/performance.md,
/// "Modes route"), so filling a large result array page by page can cost
/// more than computing it; with huge pages it costs one fault per 2 MB.  A
/// hint only: without THP support it does nothing.
void advise_huge(void* p, std::size_t bytes);

/// Storage of at least `bytes`, 2 MB-aligned and advised for huge pages when
/// bytes >= 1 MB, else plain operator new.  Free with release_huge(p, bytes).
void* allocate_huge(std::size_t bytes);
void release_huge(void* p, std::size_t bytes) noexcept;

/// Huge pages for every large block of glibc's malloc (K, its copies, the
/// vectors: what Eigen and the standard containers allocate).  Where the
/// kernel backs only memory that asks with transparent huge pages
/// (`[madvise]` in /sys/kernel/mm/transparent_hugepage/enabled, Debian's
/// default), malloc asks when GLIBC_TUNABLES holds glibc.malloc.hugetlb=1,
/// which glibc reads only when a program starts.  So restart_with_huge_pages
/// runs this program again, execv of /proc/self/exe with the same argument
/// vector (no shell) and that tunable added, and returns, doing nothing,
/// when GLIBC_TUNABLES already names glibc.malloc.hugetlb (whatever its
/// value), when the kernel's mode is not madvise, when GRAINWAVE_HUGE_PAGES
/// is 0, or when the exec fails.  (The CLI does not call it under an MPI
/// launcher, whose processes stay as it started them.)
/// The arithmetic is the same, so are the results; large cases run
/// 1.2-1.45x faster (docs/performance.md, "Huge pages").
void restart_with_huge_pages(char** argv);
/// GLIBC_TUNABLES with glibc.malloc.hugetlb=1 added to `current` (nullptr:
/// unset); empty when `current` already names glibc.malloc.hugetlb.
std::string tunables_with_huge_pages(const char* current);
/// Whether the kernel gives transparent huge pages only on request.
bool huge_pages_on_request();
/// Whether this process's malloc asks for huge pages (GLIBC_TUNABLES holds
/// glibc.malloc.hugetlb=1).
bool malloc_huge_pages();

/// std::allocator for large arrays that are filled once (recorded signals):
/// huge-page backed from 1 MB up (see allocate_huge).
template <class T>
struct HugePageAllocator {
  using value_type = T;
  HugePageAllocator() noexcept = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(allocate_huge(n * sizeof(T)));
  }
  void deallocate(T* p, std::size_t n) noexcept { release_huge(p, n * sizeof(T)); }
  template <class U>
  bool operator==(const HugePageAllocator<U>&) const noexcept { return true; }
};

/// A std::vector on HugePageAllocator.
template <class T>
using HugeVector = std::vector<T, HugePageAllocator<T>>;

/// A fixed-size array of trivial T on allocate_huge, left uninitialised, so
/// that its pages are first touched where it is filled (a HugeVector
/// zero-fills at construction): the block solver's packed Schur inverses
/// (src/modes/layer_factor.cpp).
template <class T>
class HugeBuffer {
 public:
  explicit HugeBuffer(std::size_t count)
      : bytes_((count ? count : 1) * sizeof(T)), p_(static_cast<T*>(allocate_huge(bytes_))) {}
  ~HugeBuffer() { release_huge(p_, bytes_); }
  HugeBuffer(const HugeBuffer&) = delete;
  HugeBuffer& operator=(const HugeBuffer&) = delete;
  T* data() const { return p_; }

 private:
  std::size_t bytes_;
  T* p_ = nullptr;
};

}  // namespace grainwave
