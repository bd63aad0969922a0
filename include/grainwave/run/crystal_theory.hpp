#pragma once
// The theory column of the report and of the velocity figure: the closed
// forms of the monodisperse crystal (modes/bloch.hpp, docs/theory.md
// section 9) for a case's packing spec (radius, density, overlap), contact
// law and prestress choice, whatever the case's radius spread: the crystal
// the disordered packing is made from.
#include <optional>

#include "grainwave/core/polarisation.hpp"
#include "grainwave/modes/bloch.hpp"
#include "grainwave/run/case.hpp"

namespace grainwave {

/// p_wave_closed_form / s_wave_closed_form of the case; nullopt for S with
/// tangential springs (u_x couples with th_y: no chain closed form).
std::optional<ChainClosedForm> crystal_closed_form(const Case& c, Polarisation p);

/// The crystal's value of the wave speed measured over [f_lo, f_hi] [Hz]:
/// the secant slope of its sine law, 2 pi (f_hi - f_lo) / (k(f_hi) - k(f_lo))
/// with k(f) = (2 / h) asin(f / f0) [m/s]; NaN unless 0 <= f_lo < f_hi <= f0.
double crystal_secant_speed(const ChainClosedForm& cf, double f_lo_hz, double f_hi_hz);

/// The crystal's group velocity at frequency f: V sqrt(1 - (f / f0)^2)
/// (= (w0 h / 2) cos(k h / 2) at w0 sin(k h / 2) = 2 pi f) [m/s]; NaN above f0.
double crystal_group_velocity(const ChainClosedForm& cf, double f_hz);

}  // namespace grainwave
