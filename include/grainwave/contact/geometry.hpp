#pragma once
// The geometry of one pair of spheres: separation, distance, overlap and
// normal, computed the one way every route shares (Packing::separation, the
// minimum image of ref + u).  The SIMD force loops of src/pulse/forces keep
// their own arithmetic (the same split ref + u, in arrays).
#include <cstdint>

#include "grainwave/contact/list.hpp"
#include "grainwave/core/packing.hpp"

namespace grainwave {

struct ContactGeometry {
  Vec3 d = Vec3::Zero();  ///< r_j - r_i (minimum image) [m]
  double r = 0.0;         ///< |d| [m]
  double delta = 0.0;     ///< overlap a_i + a_j - r [m] (> 0: touching)
  Vec3 n = Vec3::Zero();  ///< d / r, the unit normal from i to j
};

inline ContactGeometry contact_geometry(const Packing& p, std::uint32_t i, std::uint32_t j) {
  ContactGeometry g;
  g.d = p.separation(i, j);
  g.r = g.d.norm();
  g.delta = p.radius[i] + p.radius[j] - g.r;
  g.n = g.d / g.r;
  return g;
}

/// d, r and delta of the pair, and n only if it touches (delta > 0): the
/// prologue of loops that skip the other pairs.  Returns delta > 0.
inline bool touching_geometry(const Packing& p, std::uint32_t i, std::uint32_t j, ContactGeometry& g) {
  g.d = p.separation(i, j);
  g.r = g.d.norm();
  g.delta = p.radius[i] + p.radius[j] - g.r;
  if (g.delta <= 0.0) return false;
  g.n = g.d / g.r;
  return true;
}

/// Calls f(c, i, j, geometry) for every pair c of `contacts` whose overlap is
/// positive (whatever the stored touching flags say).
template <class F>
void for_each_touching(const Packing& p, const ContactList& contacts, F&& f) {
  for (std::size_t c = 0; c < contacts.pairs.size(); ++c) {
    const auto [i, j] = contacts.pairs[c];
    ContactGeometry g;
    if (touching_geometry(p, i, j, g)) f(c, i, j, g);
  }
}

}  // namespace grainwave
