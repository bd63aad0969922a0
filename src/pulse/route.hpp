#pragma once
// Private to src/pulse: the pieces of run_pulse (run_pulse.cpp).  The source
// (source.cpp), the recorder and the energy check (recorder.cpp), and the
// two sampling schemes (sampler.cpp, described in pulse/run_pulse.hpp).
#include <cstdint>
#include <string>
#include <vector>

#include "grainwave/pulse/integrator.hpp"
#include "grainwave/pulse/options.hpp"
#include "grainwave/pulse/record.hpp"

namespace grainwave::pulse_route {

std::string num(double x);  ///< 6 significant digits, for messages
[[noreturn]] void bad(const std::string& what);  ///< throws std::invalid_argument("pulse: " + what)

/// Throws std::invalid_argument for a source that does not fit the packing.
void validate_source(const SourceOptions& src, const Packing& packing);
/// Velocity pulse: the velocities of the source layer; tone burst: the
/// drive of the fixed layer 0.
void install_source(Dem& dem, const Packing& packing, const SourceOptions& src);

/// The energy balance |E - E0 - W| / injected (with tangential springs only
/// a gain), checked at every recorded sample and every check_steps steps.
class EnergyMonitor {
 public:
  EnergyMonitor(const ContactLaw& law, const PulseOptions& options, PulseResult& result, double e0, double ke0)
      : tangential_(law.tangential), o_(options), res_(result), e0_(e0), ke0_(ke0) {}
  /// false: blow-up, result.message says why.
  bool check(double t, double ke, double pe, double w);
  bool check(const Dem& dem) {
    return check(dem.time(), dem.kinetic_energy(), dem.potential_energy(), dem.source_work());
  }

 private:
  bool tangential_;
  const PulseOptions& o_;
  PulseResult& res_;
  double e0_, ke0_, wmax_ = 0.0;
};

/// One recorded state: the layer arrays, energies, source work and the
/// cumulative clapping counts, at a grid time (or, split sampling, at t_s).
struct Frame {
  std::vector<double> szz, sxz, uz, ux, vz, vx;
  double ke = 0.0, pe = 0.0, w = 0.0;
  std::int64_t opened = 0, closed = 0;
};

/// Captures frames of the integrator and appends samples to the result.
class Recorder {
 public:
  Recorder(Dem& dem, const Packing& packing, PulseResult& result, EnergyMonitor& monitor);
  int layers() const { return layers_; }
  void reserve(std::size_t samples);
  void capture(Frame& f);
  /// Appends the sample (t, f); false on a blow-up.
  bool push(double t, const Frame& f);
  bool record(double t) {
    capture(tmp_);
    return push(t, tmp_);
  }
  std::int64_t opened() const { return open_prev_; }  ///< openings up to the last sample
  std::int64_t closed() const { return close_prev_; }

 private:
  Dem& dem_;
  PulseResult& res_;
  EnergyMonitor& monitor_;
  int layers_;
  std::vector<double> cnt_;  // particles per layer
  std::int64_t open_prev_ = 0, close_prev_ = 0;
  Frame tmp_;
  LayerSums sums_;
};

/// Progress callback about every 2 % of the regular steps.
struct ProgressReport {
  const PulseOptions& o;
  long n_steps, every;
  void operator()(long step, double t) const {
    if (o.progress && step < n_steps && step % every == 0) o.progress(std::min(t, o.duration), o.duration);
  }
};

/// Hands the snapshots of PulseOptions::snapshot_interval to
/// PulseOptions::snapshot: called between two steps (after the step's
/// sampling), it takes every snapshot s due at dem.time() (s interval <=
/// t + 1e-6 dt).  Reads the state only; does nothing when snapshots are off.
class SnapshotClock {
 public:
  SnapshotClock(const PulseOptions& o, double dt);
  void operator()(const Dem& dem) {
    if (next_ <= last_) take(dem);
  }

 private:
  void take(const Dem& dem);
  const PulseOptions& o_;
  double dt_, eps_;
  long next_ = 0, last_ = -1;
};

/// The integration loop of each sampling scheme; false: stopped by a blow-up.
bool run_interpolated(Dem& dem, Recorder& rec, EnergyMonitor& monitor, const PulseOptions& o, PulseResult& res,
                      const ProgressReport& progress);
bool run_split(Dem& dem, Recorder& rec, EnergyMonitor& monitor, const PulseOptions& o, PulseResult& res,
               const ProgressReport& progress);

}  // namespace grainwave::pulse_route
