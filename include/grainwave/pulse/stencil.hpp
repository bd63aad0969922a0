#pragma once
// The sample stencil of Sampling::interpolate (pulse/run_pulse.hpp): the
// grid frames t_k = k dt that the sample at t_s = s * interval is built
// from, and their 6-point Lagrange weights.  The pulse route's sampler and
// the LAMMPS import (run/lammps_handoff.hpp) both take it from here, so a
// sample of LAMMPS's per-step output is interpolated as the pulse route's.
#include <array>

namespace grainwave {

struct SampleStencil {
  static constexpr int kPoints = 6;  ///< grid frames of an interpolated sample
  long k0 = 0;           ///< first grid index used
  long last = 0;         ///< last grid index used (k0 + 5; k0 on the grid)
  long floor = 0;        ///< floor(t_s / dt): the grid frame whose clapping counts the sample takes
  bool on_grid = false;  ///< |t_s / dt - n| <= 1e-9: the sample is grid frame n itself, uninterpolated
  double x = 0.0;        ///< (t_s - t_k0) / dt, in [0, 5) (0 on the grid)
  /// Lagrange weights of frames k0 .. k0 + 5 at x (on the grid: 1 for k0, the rest 0).
  std::array<double, kPoints> w = {1.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  /// Frames the sample uses: 1 on the grid, 6 otherwise.
  int points() const { return on_grid ? 1 : kPoints; }
};

/// The stencil of sample `sample` (>= 0) at t_s = sample * interval [s], on
/// the grid of step dt [s] (> 0): frames floor(t_s / dt) - 2 .. + 3, shifted
/// to start at 0 near t = 0 (one-sided there).
SampleStencil sample_stencil(long sample, double interval, double dt);

}  // namespace grainwave
