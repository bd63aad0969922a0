#pragma once
// Options of a pulse run (run_pulse, pulse/run_pulse.hpp).  The sampling
// scheme is described in pulse/run_pulse.hpp, the bonded ablation in
// pulse/integrator.hpp.
#include <functional>

#include "grainwave/pulse/source.hpp"

namespace grainwave {

struct Snapshot;  // pulse/snapshot.hpp

/// How samples at t_s = s * record_interval are obtained (see pulse/run_pulse.hpp).
enum class Sampling {
  interpolate,  ///< regular steps only; 6-point Lagrange interpolation of the grid values (default)
  split,        ///< the step containing t_s is split there (one extra force evaluation per sample)
};

struct PulseOptions {
  SourceOptions source;
  double dt = 0.0;              ///< time step [s]; 0 -> tc / dt_divisor (tc = pi sqrt(m/(2 k_n)), mean mobile mass and mean overlap)
  double dt_divisor = 50.0;     ///< default dt = tc / dt_divisor (paper: 50)
  double duration = 1.5e-3;     ///< simulated time T [s] (paper: 1.5e-3)
  double record_interval = 1e-6;  ///< sampling interval [s] (paper: 1e-6); samples at s * interval, s = 0..floor(T/interval)
  bool record = true;           ///< false: no samples (benchmarks); blow-up still checked every check_steps steps
  long check_steps = 1000;      ///< energy/NaN check every this many steps without recording, or between recorded steps
  double skin = 0.05e-3;        ///< Verlet-list skin [m] (rebuild when a particle moved more than skin/2)
  double stability_margin = 0.9;  ///< refuse dt >= margin * 2 / w_max_estimate; in (0, 1]
  bool check_stability = true;  ///< false: skip the refusal (only for tests that provoke a blow-up)
  /// Stop when |E - E0 - W_source| > tolerance x (injected energy); with
  /// tangential springs, whose sliding dissipates, only a gain E - E0 - W > tolerance x injected stops the run.
  double energy_tolerance = 0.2;
  bool reference_forces = false;  ///< use compute_forces instead of the specialised loop (tests; slower)
  Sampling sampling = Sampling::interpolate;  ///< how samples between grid times are obtained
  /// true: contacts open and close (the paper's model).  false: bonded, the
  /// contacts of t = 0 are frozen and the linear law continues through zero
  /// overlap (no clapping; linear law only, see pulse/integrator.hpp).
  bool unilateral = true;
  /// Called with (simulated time done, T) [s] from the integration loop about
  /// every 2 % of T (at most 50 times) and once at the end (t_done = T, also
  /// when the run stops early, then with the time reached).  Empty: not called.
  /// Runs on the integrating thread; keep it cheap.
  std::function<void(double t_done_s, double t_total_s)> progress;
  /// > 0: a per-particle snapshot (pulse/snapshot.hpp) at the first grid time
  /// >= s * snapshot_interval [s], s = 0 .. floor(T / snapshot_interval),
  /// handed to `snapshot`; 0: none (the default).  Does not change the run.
  double snapshot_interval = 0.0;
  std::function<void(const Snapshot&)> snapshot;
};

}  // namespace grainwave
