#pragma once
// Clocks for progress lines, debug splits and the benchmarks: process CPU
// time (user + system, steadier than wall time on a shared machine) and wall
// time.
#include <chrono>
#include <ctime>

namespace grainwave {

/// Process CPU seconds (user + system) since an arbitrary origin.
inline double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// CPU seconds of the calling thread (a benchmark's own work, without the
/// library threads it may start).
inline double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// Wall-clock seconds since construction (or the last restart()).
class Stopwatch {
 public:
  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  void restart() { start_ = Clock::now(); }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_ = Clock::now();
};

}  // namespace grainwave
