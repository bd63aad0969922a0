#include <cmath>
#include <numbers>
#include <stdexcept>

#include "grainwave/pulse/source.hpp"
#include "route.hpp"

namespace grainwave {

std::string to_string(SourceKind k) { return k == SourceKind::velocity_pulse ? "pulse" : "tone"; }
SourceKind source_kind_from_string(const std::string& s) {
  if (s == "pulse") return SourceKind::velocity_pulse;
  if (s == "tone") return SourceKind::tone_burst;
  throw std::invalid_argument("unknown source '" + s + "' (allowed: pulse, tone)");
}

namespace pulse_route {

void validate_source(const SourceOptions& src, const Packing& packing) {
  if (src.kind == SourceKind::velocity_pulse) {
    if (src.layer < 1 || src.layer > packing.nz) bad("source layer must be a mobile layer 1.." + std::to_string(packing.nz) + ", got " + std::to_string(src.layer));
    if (!std::isfinite(src.velocity)) bad("source velocity must be finite");
  } else {
    if (!(src.frequency > 0.0)) bad("tone burst frequency must be > 0 Hz, got " + num(src.frequency));
    if (!(src.cycles > 0.0)) bad("tone burst cycles must be > 0, got " + num(src.cycles));
    if (!std::isfinite(src.amplitude)) bad("tone burst amplitude must be finite");
  }
}

void install_source(Dem& dem, const Packing& packing, const SourceOptions& src) {
  const Vec3 dir = direction(src.polarisation);
  if (src.kind == SourceKind::velocity_pulse) {
    for (std::size_t i = 0; i < packing.size(); ++i)
      if (packing.layer[i] == src.layer && !packing.fixed[i]) dem.set_velocity(i, src.velocity * dir);
    return;
  }
  std::vector<std::uint32_t> wall;
  for (std::size_t i = 0; i < packing.size(); ++i)
    if (packing.layer[i] == 0 && packing.fixed[i]) wall.push_back(std::uint32_t(i));
  if (wall.empty()) bad("tone burst: the packing has no fixed layer 0 to drive");
  const double f = src.frequency, A = src.amplitude, tb = src.cycles / src.frequency;
  const Vec3 u0 = packing.u[wall.front()];
  // All wall particles share one displacement; keep them in their own places.
  for (std::uint32_t i : wall)
    if (!(packing.u[i] == u0)) bad("tone burst: the wall particles must share one initial displacement");
  dem.drive(wall, [=](double t) -> Vec3 {
    if (t <= 0.0 || t >= tb) return u0;
    const double w = std::sin(std::numbers::pi * t / tb);
    return u0 + A * w * w * std::sin(2.0 * std::numbers::pi * f * t) * dir;
  });
}

}  // namespace pulse_route
}  // namespace grainwave
