#pragma once
// Per-particle snapshots of a pulse run (PulseOptions::snapshot_interval,
// docs/output-files.md): run_pulse hands each one to
// PulseOptions::snapshot (run/pulse_stage.cpp writes them through
// io/snapshot_file.hpp).  Snapshot s is the integrator's state at the first
// regular grid time t_k = k dt >= s * snapshot_interval (s = 0 .. floor(T /
// snapshot_interval)); it is taken between two steps, after the step's
// sampling, and reads the state only, so the recorded signals are the same
// bits with and without snapshots.
#include <array>
#include <vector>

#include "grainwave/contact/network.hpp"
#include "grainwave/core/packing.hpp"

namespace grainwave {

class Dem;

struct Snapshot {
  long index = 0;       ///< s
  long step = 0;        ///< k, the regular step (round(t_k / dt))
  double time = 0.0;    ///< t_k [s]
  Packing packing;      ///< the particles with their displacements at t_k (position = ref + u [m])
  std::vector<Vec3> velocity;          ///< [m/s], shape (N)
  std::vector<Vec3> angular_velocity;  ///< [rad/s], shape (N)
  ContactNetwork contacts;             ///< the contacts exerting a force at t_k (bonded: the frozen network)
  std::vector<std::array<double, 6>> stress;  ///< per-particle stress [Pa] (contact/network.hpp particle_stress)
};

/// The snapshot of the integrator's current state.
Snapshot take_snapshot(const Dem& dem, long index);

}  // namespace grainwave
