#pragma once
// Small shared fixtures for the tests.
#include "grainwave/contact/law.hpp"
#include "grainwave/contact/list.hpp"
#include "grainwave/core/packing.hpp"

namespace grainwave::test {

/// Two spheres in a large periodic box, j displaced from i by `d`.
inline Packing pair_packing(const Vec3& d, double a_i = 1e-3, double a_j = 1e-3) {
  Packing p;
  p.box.lx = p.box.ly = 1.0;
  p.density = 2000.0;
  p.ref = {Vec3::Zero(), d};  // at the origin: separations exact to round-off of d
  p.u.assign(2, Vec3::Zero());
  p.radius = {a_i, a_j};
  p.fixed = {0, 0};
  p.layer = {1, 1};
  p.nz = 1;
  p.layer_spacing = 1.0;
  p.update_masses();
  return p;
}

/// The paper's tangential law: linear normal contacts plus k_t = 0.2 k.
inline ContactLaw frictional() {
  ContactLaw l;
  l.tangential = true;
  l.k_t = 0.2 * l.k;
  return l;
}

/// Hertz normal contacts (the default k_H).
inline ContactLaw hertz() {
  ContactLaw l;
  l.normal = NormalModel::hertz;
  return l;
}

}  // namespace grainwave::test
