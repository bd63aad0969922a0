#pragma once
#include <omp.h>

#include <algorithm>
#include <exception>
#include <mutex>

namespace grainwave {
/// Threads of the numerical libraries (OpenBLAS, OpenMP in CHOLMOD).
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

/// For its scope, OpenMP teams no larger than the library thread count
/// (omp_set_dynamic on the calling thread; restored after): CHOLMOD's
/// supernodal factorisation opens a team of 4 threads whatever
/// omp_set_num_threads says, which on 2 cores costs more in context
/// switches than it gains (docs/performance.md).  Around CHOLMOD's
/// factorisations only: dynamic teams also shrink with the load average,
/// which grainwave's own loops must not do.
class ScopedBoundedTeams {
 public:
  ScopedBoundedTeams();
  ~ScopedBoundedTeams();
  ScopedBoundedTeams(const ScopedBoundedTeams&) = delete;
  ScopedBoundedTeams& operator=(const ScopedBoundedTeams&) = delete;

 private:
  int previous_;
};

/// The cores this process may run on (sched_getaffinity), at least 1.
int available_cores();

/// Threads of grainwave's own loops (parallel_chunks, parallel_tasks): the
/// DEM force loops, KPM, assembly, analyses, realisations.  1 before any
/// call; the command line sets it from --threads (default available_cores()).
void set_threads(int n);
int threads();

/// The first exception of the bodies of a parallel region: run(f) calls f and
/// keeps what it throws (the first one only); rethrow() after the region.
class FirstException {
 public:
  template <class F>
  void run(F&& f) {
    try {
      f();
    } catch (...) {
      const std::lock_guard<std::mutex> lock(m_);
      if (!error_) error_ = std::current_exception();
    }
  }
  void rethrow() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  std::exception_ptr error_;
  std::mutex m_;
};

/// Calls body(begin, end) once for every chunk [c grain, min(n, (c+1) grain))
/// of [0, n), on up to threads() threads.  The chunks depend on n and grain
/// only, never on the thread count: a body that writes only what belongs to
/// its chunk (and sums only within it) gives the same bits for any thread
/// count.  Inside another parallel region the chunks run in order on the
/// calling thread.  The first exception thrown by a body is rethrown here
/// after all chunks have finished.
template <class Body>
void parallel_chunks(long n, long grain, Body&& body) {
  if (n <= 0) return;
  if (grain < 1) grain = 1;
  const long chunks = (n + grain - 1) / grain;
  const int t = int(std::min<long>(threads(), chunks));
  if (t <= 1 || omp_in_parallel()) {
    for (long c = 0; c < chunks; ++c) body(c * grain, std::min(n, (c + 1) * grain));
    return;
  }
  FirstException error;
#pragma omp parallel for schedule(static) num_threads(t)
  for (long c = 0; c < chunks; ++c) error.run([&] { body(c * grain, std::min(n, (c + 1) * grain)); });
  error.rethrow();
}

/// Runs task(i) for i in [0, count), up to threads() at a time (dynamic
/// order: each task must be independent of the others and write only its own
/// results).  The first exception is rethrown after all tasks have finished.
template <class Task>
void parallel_tasks(int count, Task&& task) {
  if (count <= 0) return;
  const int t = std::min(threads(), count);
  if (t <= 1 || omp_in_parallel()) {
    for (int i = 0; i < count; ++i) task(i);
    return;
  }
  FirstException error;
#pragma omp parallel for schedule(dynamic, 1) num_threads(t)
  for (int i = 0; i < count; ++i) error.run([&] { task(i); });
  error.rethrow();
}
}  // namespace grainwave
