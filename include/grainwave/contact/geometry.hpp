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
  Vec3 d;        ///< r_j - r_i (minimum image) [m]
  double r;      ///< |d| [m]
  double delta;  ///< overlap a_i + a_j - r [m] (> 0: touching)
  Vec3 n;        ///< d / r, the unit normal from i to j
};

inline ContactGeometry contact_geometry(const Packing& p, std::uint32_t i, std::uint32_t j) {
  ContactGeometry g;
  g.d = p.separation(i, j);
  g.r = g.d.norm();
  g.delta = p.radius[i] + p.radius[j] - g.r;
  g.n = g.d / g.r;
  return g;
}

/// Calls f(c, i, j, geometry) for every pair c of `contacts` whose overlap is
/// positive (whatever the stored touching flags say).
template <class F>
void for_each_touching(const Packing& p, const ContactList& contacts, F&& f) {
  for (std::size_t c = 0; c < contacts.pairs.size(); ++c) {
    const auto [i, j] = contacts.pairs[c];
    const ContactGeometry g = contact_geometry(p, i, j);
    if (g.delta <= 0.0) continue;
    f(c, i, j, g);
  }
}

}  // namespace grainwave
