#pragma once
// Polarisation of a plane wave along the stacking direction z: P moves the
// particles along z (compressional), S along x (shear).  Shared by the pulse
// source, the plane waves of the spectral function, the modal response, the
// recorded stress component and every name in files and reports.
#include <optional>
#include <string_view>

#include "grainwave/core/geometry.hpp"

namespace grainwave {

enum class Polarisation { P, S };

/// Cartesian index of the displacement: 2 (z) for P, 0 (x) for S.
constexpr int component(Polarisation p) { return p == Polarisation::P ? 2 : 0; }

/// Unit vector of the displacement: e_z for P, e_x for S.
inline Vec3 direction(Polarisation p) { return p == Polarisation::P ? Vec3(0, 0, 1) : Vec3(1, 0, 0); }

/// "P" or "S", as in case files, HDF5 attributes, summary.json and reports.
constexpr const char* name(Polarisation p) { return p == Polarisation::P ? "P" : "S"; }

/// The layer stress that carries the wave: "sigma_zz" for P, "sigma_xz" for S.
constexpr const char* stress_name(Polarisation p) { return p == Polarisation::P ? "sigma_zz" : "sigma_xz"; }

/// "P" or "S" (also lower case); nullopt for anything else.
constexpr std::optional<Polarisation> parse_polarisation(std::string_view s) {
  if (s == "P" || s == "p") return Polarisation::P;
  if (s == "S" || s == "s") return Polarisation::S;
  return std::nullopt;
}

}  // namespace grainwave
