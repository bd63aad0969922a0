#include "grainwave/run/crystal_theory.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace grainwave {

std::optional<ChainClosedForm> crystal_closed_form(const Case& c, Polarisation p) {
  if (p == Polarisation::S && c.contact.tangential) return std::nullopt;
  return p == Polarisation::P ? p_wave_closed_form(c.packing.fcc, c.contact, c.modes.prestress)
                              : s_wave_closed_form(c.packing.fcc, c.contact, c.modes.prestress);
}

double crystal_secant_speed(const ChainClosedForm& cf, double f_lo, double f_hi) {
  if (!(f_lo >= 0.0 && f_lo < f_hi && f_hi <= cf.f0)) return std::numeric_limits<double>::quiet_NaN();
  const double k_lo = 2.0 / cf.h * std::asin(f_lo / cf.f0), k_hi = 2.0 / cf.h * std::asin(f_hi / cf.f0);
  return 2.0 * std::numbers::pi * (f_hi - f_lo) / (k_hi - k_lo);
}

double crystal_group_velocity(const ChainClosedForm& cf, double f) {
  if (!(f >= 0.0 && f <= cf.f0)) return std::numeric_limits<double>::quiet_NaN();
  const double x = f / cf.f0;
  return cf.speed * std::sqrt(1.0 - x * x);
}

}  // namespace grainwave
