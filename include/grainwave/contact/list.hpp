#pragma once
// Candidate contact pairs (a Verlet list with skin, built with a cell list),
// the tangential-spring history of each pair, and the force evaluation every
// route shares (relaxation, integrator, finite-difference checks).
#include <cstdint>
#include <vector>

#include "grainwave/contact/law.hpp"
#include "grainwave/core/packing.hpp"

namespace grainwave {

struct Pair {
  std::uint32_t i, j;  ///< particle indices, i < j; at most one pair per (i, j) (minimum image)
};

/// Pairs whose surfaces are closer than `skin` when built, plus the spring
/// history per pair.  Pairs of two fixed particles are never listed.
class ContactList {
 public:
  /// skin [m] >= 0: extra distance within which pairs are kept; the list is
  /// rebuilt when some particle has moved more than skin/2 since the build.
  explicit ContactList(double skin = 0.0) : skin_(skin) {}

  /// Rebuild from scratch with a cell list; keeps xi of pairs that persist.
  void build(const Packing& p);
  /// Rebuild only if a particle moved more than skin/2 since the last build.
  /// Returns true when it rebuilt.
  bool update(const Packing& p);
  /// The springs of the pairs of `other` that are also pairs here (by (i, j));
  /// the other pairs keep theirs.  The one transfer of spring history
  /// (rebuilds, the integrator's own list, a packing read from a file).
  void copy_springs_from(const ContactList& other);

  double skin() const { return skin_; }
  std::size_t size() const { return pairs.size(); }
  std::size_t builds() const { return builds_; }

  std::vector<Pair> pairs;          ///< candidate pairs
  std::vector<Vec3> xi;             ///< tangential spring per pair [m] (zero when frictionless)
  std::vector<std::uint8_t> touching;  ///< overlap > 0 at the last force evaluation

 private:
  double skin_;
  std::vector<Vec3> u_at_build_;
  std::size_t builds_ = 0;
};

/// Per-particle forces and torques, and totals, of one evaluation.
struct ForceField {
  std::vector<Vec3> force;    ///< total contact force on each particle [N], shape (N)
  std::vector<Vec3> torque;   ///< total torque on each particle [N m], shape (N)
  double energy = 0.0;        ///< elastic energy of all contacts [J]
  std::size_t contacts = 0;   ///< pairs with overlap > 0
  std::size_t sliding = 0;    ///< contacts at the Coulomb limit
  double normal_force_sum = 0.0;  ///< sum of f_n over contacts [N]
  double mean_contact_force() const { return contacts ? normal_force_sum / contacts : 0.0; }
};

/// Velocities that advance the tangential springs: xi += P v_rel dt, with
/// v_rel = v_j - v_i - (a_i w_i + a_j w_j) x n (docs/theory.md section 2).
struct SpringRates {
  const std::vector<Vec3>& velocity;          ///< [m/s], shape (N)
  const std::vector<Vec3>& angular_velocity;  ///< [rad/s], shape (N)
  double dt;                                   ///< [s]
};

/// Evaluate all contact forces.  With rates (and law.tangential), every
/// touching pair's spring is first rotated into the current tangent plane,
/// advanced by the rates, then capped (Coulomb); a pair that no longer
/// touches loses its spring.  Without rates the springs are used as stored.
void compute_forces(const Packing& p, const ContactLaw& law, ContactList& contacts,
                    ForceField& out, const SpringRates* rates = nullptr);

/// Largest |force| over mobile particles [N].
double max_mobile_force(const Packing& p, const ForceField& f);

}  // namespace grainwave
