#include "grainwave/util/threads.hpp"

#include <omp.h>
#include <sched.h>

extern "C" void openblas_set_num_threads(int);
// OpenBLAS (pthreads build) starts its server threads when the library is
// loaded, before main, and each spins in sched_yield for ~0.1-0.2 s before
// it sleeps: CPU time taken from the other cores by every process, even
// with one library thread.  blas_thread_shutdown_ ends them (OpenBLAS calls
// it itself around fork; a later threaded BLAS call would start them again).
// Weak: absent from other BLAS builds, then not called.
extern "C" int blas_thread_shutdown_(void) __attribute__((weak));

namespace grainwave {
namespace {
int current_library_threads = 1;
int current_threads = 1;
}  // namespace

void set_library_threads(int n) {
  if (n < 1) n = 1;
  current_library_threads = n;
  openblas_set_num_threads(n);
  omp_set_num_threads(n);
  // At the first call only (the command line's count): a process that runs
  // with one library thread never needs the server.
  static bool first = true;
  if (first && n == 1 && blas_thread_shutdown_) blas_thread_shutdown_();
  first = false;
}

int library_threads() { return current_library_threads; }

ScopedLibraryThreads::ScopedLibraryThreads(int n) : previous_(current_library_threads) {
  if (n != previous_) set_library_threads(n);
}

ScopedLibraryThreads::~ScopedLibraryThreads() {
  if (current_library_threads != previous_) set_library_threads(previous_);
}

ScopedBoundedTeams::ScopedBoundedTeams() : previous_(omp_get_dynamic()) { omp_set_dynamic(1); }

ScopedBoundedTeams::~ScopedBoundedTeams() { omp_set_dynamic(previous_); }

int available_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) {
    const int n = CPU_COUNT(&set);
    if (n > 0) return n;
  }
  const int n = omp_get_num_procs();
  return n > 0 ? n : 1;
}

void set_threads(int n) { current_threads = n < 1 ? 1 : n; }

int threads() { return current_threads; }
}  // namespace grainwave
