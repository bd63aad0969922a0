#pragma once
// Structure of a (relaxed) packing: contacts, coordination, rattlers and the
// static stress of every layer.
#include <cstdint>
#include <vector>

#include "grainwave/contact/list.hpp"

namespace grainwave {

struct Structure {
  std::vector<int> contacts_per_particle;  ///< touching contacts of each particle (all contacts), shape (N)
  std::vector<std::uint8_t> rattler;       ///< 1 if removed by the recursive rattler rule, shape (N)
  std::size_t rattlers = 0;
  std::size_t contacts = 0;                ///< touching pairs (including wall contacts)
  int min_contacts = 4;                    ///< rattler rule: fewer than this -> rattler
  double coordination = 0.0;               ///< mean contacts per mobile particle (all mobile particles)
  double coordination_backbone = 0.0;      ///< mean contacts per mobile non-rattler, counting only non-rattler contacts
  double mean_contact_force = 0.0;         ///< mean f_n over touching contacts [N]
  double max_force = 0.0;                  ///< largest |force| on a mobile particle [N]
  /// Static virial stress per lattice layer l = 0..nz+1 [Pa] (contact/virial.hpp):
  /// sigma_ab(l) = 1/(lx ly h) sum_{i in l} sum_{c of i} 1/2 f^(j)_a r_b, with
  /// f^(j) the force on the other particle and r = r_j - r_i (compression > 0).
  std::vector<double> sigma_zz, sigma_xz;
};

/// Rattler rule: particles with fewer than min_contacts contacts to fixed or
/// non-rattler particles are rattlers, applied recursively until none is
/// left; fixed particles are never rattlers.  min_contacts: 4 frictionless,
/// 2 with tangential springs (docs/theory.md section 1).
int default_min_contacts(const ContactLaw& law);

/// Analyse the packing as it is (evaluates forces with the stored springs).
Structure analyse_structure(const Packing& p, const ContactLaw& law, ContactList& contacts,
                            int min_contacts = -1);

}  // namespace grainwave
