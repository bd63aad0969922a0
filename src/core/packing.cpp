#include "grainwave/core/packing.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace grainwave {

std::size_t Packing::mobile_count() const {
  return static_cast<std::size_t>(std::count(fixed.begin(), fixed.end(), 0));
}

double Packing::max_radius() const {
  return radius.empty() ? 0.0 : *std::max_element(radius.begin(), radius.end());
}

void Packing::update_masses() {
  mass.resize(size());
  inertia.resize(size());
  for (std::size_t i = 0; i < size(); ++i) {
    const double a = radius[i];
    mass[i] = 4.0 / 3.0 * std::numbers::pi * a * a * a * density;
    inertia[i] = 0.4 * mass[i] * a * a;
  }
}

Packing make_fcc(const FccSpec& s) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("FCC packing: " + what); };
  if (s.nx < 3 || s.ny < 3) fail("nx and ny must be >= 3 (minimum image), got " + std::to_string(s.nx) + " x " + std::to_string(s.ny));
  if (s.nz < 1) fail("nz must be >= 1, got " + std::to_string(s.nz));
  if (!(s.radius > 0)) fail("radius must be > 0");
  if (!(s.density > 0)) fail("density must be > 0");
  if (!(s.overlap >= 0 && s.overlap < s.radius)) fail("overlap must be in [0, radius)");

  const double d = 2.0 * s.radius - s.overlap;
  const double h = d / std::numbers::sqrt2;
  Packing p;
  p.box.lx = s.nx * d;
  p.box.ly = s.ny * d;
  p.nz = s.nz;
  p.layer_spacing = h;
  p.density = s.density;
  const int n_layers = s.nz + 2;
  const std::size_t n = static_cast<std::size_t>(n_layers) * s.nx * s.ny;
  p.ref.reserve(n);
  for (int l = 0; l < n_layers; ++l) {
    const double shift = (l % 2) * 0.5 * d;
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        p.ref.emplace_back(i * d + shift, j * d + shift, l * h);
        p.layer.push_back(l);
        p.fixed.push_back(l == 0 || l == n_layers - 1 ? 1 : 0);
      }
  }
  p.u.assign(n, Vec3::Zero());
  p.radius.assign(n, s.radius);
  p.update_masses();
  return p;
}

Random::Random(std::uint64_t seed) : engine_(seed) {}

double Random::uniform() {
  // 53 random bits -> [0, 1): exact and identical on every platform.
  return static_cast<double>(engine_() >> 11) * 0x1.0p-53;
}

double Random::uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

void randomise_radii(Packing& p, double da, std::uint64_t seed) {
  if (!(da >= 0)) throw std::invalid_argument("radius spread Da must be >= 0");
  Random rng(seed);
  for (auto& a : p.radius) {
    if (da >= a) throw std::invalid_argument("radius spread Da must be smaller than the radius");
    a += rng.uniform(-da, da);
  }
  p.update_masses();
}

}  // namespace grainwave
