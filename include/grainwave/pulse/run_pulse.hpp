#pragma once
// The pulse route (docs/theory.md section 11): integrate a packing with a
// wave source (pulse/source.hpp) on the integrator of pulse/integrator.hpp
// and record the layer signals (pulse/record.hpp).
//
// Sampling at exact times.  Samples are taken at t_s = s * record_interval
// (s = 0, 1, ...) whatever dt is.  Two ways (PulseOptions::sampling):
//
// - Sampling::interpolate (default).  The integrator runs on the regular grid
//   t_n = n dt only; every recorded quantity (layer stress, mean displacement
//   and velocity, energies, source work) is evaluated at the grid times and
//   the sample at t_s is the Lagrange interpolant through the 6 grid values
//   t_{n-2} .. t_{n+3} around it (n = floor(t_s / dt); one-sided near t = 0;
//   the run continues up to 3 regular steps past T so that the last samples
//   are centred too).  A sample that falls on a grid time (|t_s - t_n| <=
//   1e-9 dt) is that grid value, uninterpolated.  Error bound: for a signal
//   component of angular frequency w and amplitude A the interpolation errs by
//   at most |prod_q (x - q)| / 6! (w dt)^6 A, i.e. 4.9e-3 (w dt)^6 A for the
//   centred stencil and 2.1e-2 (w dt)^6 A for the one-sided ones; at the band
//   edge of the paper's packing (49.2 kHz) and dt = tc/50 (w dt = 0.126) that
//   is 2e-8 A (8e-8 A near t = 0), against the integrator's own phase error of
//   (w dt)^2/24 = 6.6e-4 per radian of phase.  Quadratic quantities (energies)
//   carry 2 w: 1.2e-6.  Clapping counts are integers: a sample counts the
//   openings and closings detected at the grid evaluations up to t_s.  The
//   signals are those of the regular-step trajectory;
//   tests/pulse/test_integrator.cpp compares them with the closed-form Verlet
//   trajectory of a harmonic layer and with the split-step route below.
// - Sampling::split (the earlier scheme, kept as an independent route for
//   tests).  A step of the regular grid that contains a sample time is split
//   there into two Verlet steps (t_n -> t_s -> t_n+1), so every sample is a
//   true integrator state (positions, velocities, forces, springs, energy all
//   consistent at t_s).  Cost: one extra force evaluation per sample that does
//   not fall on a grid time (+41 % evaluations at dt = tc/50 and samples every
//   1e-6 s), and the split steps change the trajectory (a different O(dt^2)
//   phase error from the regular grid's).  When dt exceeds the interval every
//   step is split, i.e. the effective step is at most the interval.
// With record = false the run takes ceil(T/dt) regular steps, the last one
// shortened to end at T.
//
// Units SI throughout.  Layer arrays have n_layers = nz + 2 entries (layer 0 =
// bottom wall, the source side; 1..nz mobile; nz+1 top wall).
#include "grainwave/contact/law.hpp"
#include "grainwave/contact/list.hpp"
#include "grainwave/core/packing.hpp"
#include "grainwave/pulse/options.hpp"
#include "grainwave/pulse/record.hpp"

namespace grainwave {

/// Run the source on a copy of the packing (the packing should be in static
/// equilibrium) and record.  `contacts`, if given, supplies the tangential
/// springs of the relaxed state (frictional packings); otherwise springs start
/// at zero.  Throws std::invalid_argument for bad options, including a dt
/// beyond the stability limit (the message states the limit).  Does not throw
/// on a blow-up: result.completed is false and result.message says why.
PulseResult run_pulse(const Packing& packing, const ContactLaw& law, const PulseOptions& options,
                      const ContactList* contacts = nullptr);

}  // namespace grainwave
