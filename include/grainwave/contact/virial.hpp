#pragma once
// The static layer stress of the touching contacts (docs/theory.md section 3):
//   sigma_ab(l) = 1/(lx ly h) sum_{i in l} sum_{c of i} 1/2 f^(j)_a r_b,
// f^(j) the force on the other particle, r = r_j - r_i (compression > 0);
// each contact counts for the layers of both its particles.  Used by
// analyse_structure, the DEM's reference force loop and the modal response.
#include <cstdint>
#include <vector>

#include "grainwave/contact/law.hpp"
#include "grainwave/contact/list.hpp"
#include "grainwave/core/packing.hpp"

namespace grainwave {

/// Layer stress components [Pa], [nz + 2] each.
struct LayerVirial {
  std::vector<double> zz, xz;
};

/// Adds the virial of one contact (i, j) with separation r and force f_j on j
/// to the layers of i and j (layers outside 0..nz+1 are skipped).
inline void add_contact_virial(const Packing& p, std::uint32_t i, std::uint32_t j, const Vec3& r, const Vec3& f_j,
                               double volume, LayerVirial& s) {
  const int layers = int(s.zz.size());
  for (auto k : {i, j}) {
    const int l = p.layer[k];
    if (l < 0 || l >= layers) continue;
    s.zz[l] += 0.5 * f_j.z() * r.z() / volume;
    s.xz[l] += 0.5 * f_j.x() * r.z() / volume;
  }
}

/// The layer stress of the contacts flagged touching in `contacts`: normal
/// force of `law` plus, with law.tangential, the stored springs -k_t xi.
LayerVirial layer_virial(const Packing& p, const ContactLaw& law, const ContactList& contacts);

}  // namespace grainwave
