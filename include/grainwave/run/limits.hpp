#pragma once
// What a case will cost, known from the case file alone: memory and work of
// every stage, checked against the machine before any work starts.  `grainwave
// check` prints the estimates; every verb refuses a case whose peak memory
// exceeds the limit, saying which key to lower (docs/security.md, "Limits").
//
// The estimates are upper bounds of the large arrays each stage allocates
// (the recorded signals, K and its factor, the KPM vectors, dense matrices),
// not of every byte; they are meant to tell a 1 GB run from a 1 TB one.
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "grainwave/run/case.hpp"
#include "grainwave/util/timer.hpp"

namespace grainwave {

struct StageEstimate {
  std::string stage;      ///< "relax", "pulse", "modes: kpm", ...
  double bytes = 0.0;     ///< peak memory of its large arrays [bytes]
  double work = 0.0;      ///< its dominant operation count (particle-steps, flops, ...)
  std::string work_unit;  ///< what `work` counts
  std::string lower;      ///< the case keys that lower it
  /// Expected time [s] from the cost model calibrated on this machine
  /// (docs/performance.md, "Estimates of grainwave check"); an order of magnitude, not a promise.
  double seconds = 0.0;
  std::string basis{};    ///< what `seconds` is scaled from ("dsytrd at 20 GFLOP/s-equivalent ...")
  /// Checked against the memory limit by check_resources (the cross-check's
  /// modal superposition only when asked for; shown by `grainwave check` either way).
  bool checked = true;
};

struct ResourceEstimate {
  double particles = 0.0;   ///< including the fixed walls
  double dofs = 0.0;        ///< of the dynamical matrix (3 or 6 per mobile particle)
  std::vector<StageEstimate> stages;
  /// The largest stage (stages run one after another; the packing stays).
  const StageEstimate* peak() const;
};

/// Estimates for one realisation of `c` (every realisation of an ensemble
/// costs the same and they run one after another): relax, pulse, modes (KPM
/// or full spectrum, window), dispersion, crosscheck (tables), crosscheck:
/// modal superposition, figures.  `dense_crosscheck`: the cross-check's
/// diagonalisation with vectors (crosscheck --modal) is checked against the
/// memory limit too (it is listed, unchecked, otherwise).
ResourceEstimate estimate_resources(const Case& c, bool dense_crosscheck = false);

/// Entries of a nested-dissection factor of K - sigma M for the case's
/// column (q DOFs per particle, P mobile particles, nx ny per layer):
/// 19 q^2 P sqrt(nx ny), by which the window and the spectrum slicing of
/// solver = "slepc" (MUMPS) are sized; an upper bound of CHOLMOD's METIS
/// analysis of such columns (modes/shift_invert.hpp symbolic_fill,
/// bench/factor_fill.cpp).
double nested_dissection_factor_entries(const Case& c);

/// Memory grainwave may use [bytes]: GRAINWAVE_MEMORY_BYTES when set, else the
/// smaller of the physical memory and the cgroup limit, times 0.8.
double memory_limit_bytes();

/// Disk the snapshot files of a case may use [bytes]: GRAINWAVE_DISK_BYTES when
/// set, else 0.8 x the free space of the current directory's file system.
double disk_limit_bytes();
/// Snapshots of one pulse run ([pulse] snapshot_interval_s; 0 when off) and their size on disk [bytes].
double snapshot_count(const Case& c);
double snapshot_disk_bytes(const Case& c);

/// Throws CaseError (file, the keys to lower, the estimate and the limit)
/// when a stage would need more than memory_limit_bytes(), or when a count is
/// beyond what the tool supports (seeds; snapshots: at most 100000, their
/// files within disk_limit_bytes()).
void check_resources(const Case& c, bool dense_crosscheck = false);

/// "1.5 GB" etc.
std::string format_bytes(double bytes);
/// "~35 s", "~4.2 min", "~6.1 h": a time estimate without false precision.
std::string format_seconds(double seconds);

class Progress;

/// Progress lines of a full-spectrum solve, fed by ModeRequest::stage_progress:
/// a line when each stage starts, then at most every 5 s (util/progress.hpp),
///   LABEL: stage 2/4 tridiagonalisation: 40 % (expected total ~35 s CPU ...), 3.1 s elapsed, ~4.6 s left
/// with the expected total of the cost model (plan_full_spectrum).  Disabled: prints nothing.
class SpectrumProgress {
 public:
  SpectrumProgress(std::string label, double expected_cpu_seconds, bool enabled);
  ~SpectrumProgress();
  /// For ModeRequest::stage_progress; empty when disabled.
  std::function<void(int stage, int stages, const char* name, double fraction)> callback();

 private:
  std::string label_;
  double expected_;
  bool enabled_;
  int stage_ = -1;
  std::unique_ptr<Progress> line_;
  Stopwatch clock_;
};

}  // namespace grainwave
