#pragma once
// The contact network of a packing, contact by contact (what the viewers and
// the file writers need: packing.h5 /contacts/network, contacts.vtp, the
// pulse snapshots), and the per-particle stress it implies.
//
// One entry per touching pair (i, j), i < j: the overlap delta = a_i + a_j - r
// [m], the branch vector d = r_j - r_i (minimum image) [m], the normal force
// f_n [N] (> 0: compression; < 0 only for bonded contacts in tension) along
// n = d / r from i to j, and the tangential force on j, f_t = -k_t xi [N]
// (zero without tangential springs).  The force on j is f_n n + f_t.
//
// Per-particle stress (the layer stress of contact/virial.hpp divided among
// the particles): sigma_ab(i) = 1/V sum_{c of i} 1/2 f^(j)_a d_b, with
// V = lx ly h / (particles in i's layer), the volume a particle of the layer
// occupies; compression > 0.  The mean over the particles of a layer is the
// layer stress of layer_virial, component by component.
#include <array>
#include <cstdint>
#include <vector>

#include "grainwave/contact/law.hpp"
#include "grainwave/contact/list.hpp"
#include "grainwave/core/packing.hpp"

namespace grainwave {

struct ContactNetwork {
  std::vector<Pair> pairs;                ///< (i, j), i < j
  std::vector<double> overlap;            ///< [m]
  std::vector<double> normal_force;       ///< f_n [N]
  std::vector<Vec3> tangential_force;     ///< on j [N]
  std::vector<Vec3> branch;               ///< r_j - r_i [m]
  std::size_t size() const { return pairs.size(); }
  /// Force on j of contact c [N].
  Vec3 force_on_j(std::size_t c) const { return normal_force[c] * branch[c].normalized() + tangential_force[c]; }
};

/// The pairs of `contacts` with positive overlap, normal force of `law`
/// and, with law.tangential, the stored springs (as layer_virial counts them).
ContactNetwork contact_network(const Packing& p, const ContactLaw& law, const ContactList& contacts);

/// Adds one contact to a network (the integrator's own list uses this with
/// its pair arrays and the bonded law).
void add_contact(ContactNetwork& net, const Pair& pair, double overlap, double normal_force, const Vec3& f_t,
                 const Vec3& branch);

/// Components of the per-particle stress, in this order.
inline constexpr std::array<const char*, 6> kStressComponents{"xx", "yy", "zz", "xy", "xz", "yz"};

/// Per-particle stress [Pa] (see above), components in kStressComponents order.
std::vector<std::array<double, 6>> particle_stress(const Packing& p, const ContactNetwork& net);

}  // namespace grainwave
