#pragma once
namespace grainwave {
/// Number of threads the numerical libraries (OpenBLAS, OpenMP in CHOLMOD)
/// may use.  grainwave itself is single-threaded; on a shared 2-core machine
/// spinning library threads cost more than they bring, so the CLI and the
/// benchmarks default to 1.
void set_library_threads(int n);

/// The thread count last set with set_library_threads (1 before any call).
int library_threads();

/// Sets the library thread count for a scope and restores the previous one
/// at its end.  Threaded BLAS kernels (OpenBLAS's dsyrk, dtrsm and dpotrf
/// inside CHOLMOD's supernodal factorisation) split their sums differently
/// for each thread count, so results that must not depend on --threads are
/// computed under `ScopedLibraryThreads one(1)`.
class ScopedLibraryThreads {
 public:
  explicit ScopedLibraryThreads(int n);
  ~ScopedLibraryThreads();
  ScopedLibraryThreads(const ScopedLibraryThreads&) = delete;
  ScopedLibraryThreads& operator=(const ScopedLibraryThreads&) = delete;

 private:
  int previous_;
};
}  // namespace grainwave
