#pragma once
// The discrete element integrator of the pulse route (docs/theory.md
// section 11); run_pulse (pulse/run_pulse.hpp) drives it with a source and a
// recorder.
//
// Integrator.  Velocity Verlet for translations and rotations of spheres
// (I omega' = torque), no damping.  One step of length tau from time t:
//   v   += F/m tau/2,  w += T/I tau/2        (half kick, forces at t)
//   u   += v tau                              (drift; driven wall set to u_wall(t + tau))
//   F, T = forces at t + tau; the tangential springs advance by the half-step
//          relative velocity, xi += P v_rel(t + tau/2) tau, which is exactly
//          the central difference of the contact-point displacement
//   v   += F/m tau/2,  w += T/I tau/2        (half kick, forces at t + tau)
// Contact forces come from ContactLaw (normal_response, tangential_response,
// rotate_spring), evaluated over the pairs of a Verlet list with skin
// (ContactList::build when a particle moved more than skin/2), so contacts
// may open and close (clapping: a touching flag per pair; every change
// between two force evaluations counts as one opening or closing).  The force
// loops are specialised copies of compute_forces: structure of arrays, the
// constant minimum-image reference separation of each pair precomputed (the
// same split r_j - r_i = (ref_j - ref_i) + (u_j - u_i) as
// Packing::separation), the contact model a template parameter.
// - Frictionless (the paper's runs): two passes without write conflicts, over
//   blocks of 64 particles so that the pair results are still in cache.
//   Pass 1, over the pairs (i, j) with i in the block: separation, overlap,
//   normal force, stored per pair as one 32-byte record (f_x, f_z, f_y, r_z)
//   with no store to a particle.  Pass 2, over the particles of the block:
//   the force is the sum over the pairs with j = p (a list per particle)
//   minus the sum over those with i = p (a contiguous run, pairs being sorted
//   by i); the virials of the layer stress and the second half kick are
//   formed there.  The passes exist as a generic loop (x86-64 baseline,
//   vectorised by the compiler) and as versions chosen at run time: pass 1
//   with AVX2 (four pairs at a time) and AVX-512 (eight), the displacements
//   read as one row (u_x, u_y, u_z, 0) per particle and the records
//   transposed in registers; pass 2 with AVX2, one whole record per load.
//   All do the same floating-point operations in the same order without FMA,
//   so forces, velocities and the recorded signals are the same bit for bit
//   (only the potential energy is summed in another order); util/simd.hpp
//   (set_isa_limit, GRAINWAVE_SIMD) selects a narrower set.
//   Touching flags are kept as 0.0/1.0 per pair; only an evaluation in which
//   some pair opened or closed updates the counters pair by pair.
// - Tangential springs: the same two passes.  Pass 1 (generic / AVX2 /
//   AVX-512 versions of one text, forces/friction_pass.inc, vectorised by the
//   compiler) evaluates the inline ContactLaw kernels (normal_response,
//   rotate_spring, tangential_response) with their branches as selects, the
//   spring xi stored in the pair's slot of the list (the list is built once
//   and kept while no particle moved more than skin/2; a rebuild carries the
//   springs over), and writes the force on j, the torques on i and j and the
//   virial terms per pair; pass 2 sums them per particle and applies the
//   second half kick (v and w).  The same operations in the same order as the
//   earlier one-pass loop, so the same bits.
// - Threads: pass 1 and pass 2 block by block over a contiguous range of
//   blocks per thread (forces/blocks.hpp); the drift and kicks per chunk of
//   particles, the layer sums per layer.  Sums over blocks are kept per block
//   and summed in block order: the recorded signals do not depend on the
//   thread count (docs/theory.md section 11).
// The loops live in src/pulse/forces/ (frictionless.cpp, tangential.cpp,
// reference.cpp, blocks.hpp).  `dem_forces` exposes the loops so a test can compare them with
// compute_forces; Dem(..., reference_forces = true) runs the integrator on
// compute_forces itself.
//
// Bonded contacts (PulseOptions::unilateral = false).  The contact network of
// the packing at t = 0 is frozen: the pairs touching at t = 0 stay in contact
// whatever their overlap, no other pair ever exerts a force, and the linear
// normal law f_n = k delta continues through delta <= 0 (tension).  This is
// the linear(ised) system the modal superposition solves, i.e. an ablation
// that removes clapping; opened/closed counts stay zero.  Hertz contacts are
// refused (std::invalid_argument): their law has no continuation through zero
// overlap.  Tangential springs behave as with unilateral contacts (the Coulomb
// cap mu max(f_n, 0) releases them under tension).  The Verlet list is not
// rebuilt (no new contact can form).
//
// Units SI throughout.  Layer arrays have n_layers = nz + 2 entries (layer 0 =
// bottom wall, the source side; 1..nz mobile; nz+1 top wall).
#include <cstdint>
#include <functional>
#include <vector>

#include "grainwave/contact/list.hpp"
#include "grainwave/contact/network.hpp"
#include "grainwave/core/packing.hpp"

namespace grainwave {

/// Same result as compute_forces(p, law, contacts, out, rates) (forces,
/// torques, energy, contacts, sliding, normal_force_sum; springs and touching
/// flags updated), computed by the DEM's specialised force loop.
void dem_forces(const Packing& p, const ContactLaw& law, ContactList& contacts, ForceField& out,
                const SpringRates* rates = nullptr);

/// Sums over the particles of each layer [n_layers] of u_z, u_x [m] and
/// v_z, v_x [m/s] (divide by the layer's particle count for the means).
struct LayerSums {
  std::vector<double> u_z, u_x, v_z, v_x;
};

/// The integrator on its own (run_pulse uses it).  Holds a copy of the
/// packing; positions, velocities and springs live in arrays inside.
class Dem {
 public:
  /// dt [s] > 0.  Builds the contact list (skin [m]) and the initial forces
  /// (springs as stored in `contacts`, if given, else zero).
  Dem(const Packing& packing, const ContactLaw& law, double dt, double skin,
      bool reference_forces = false, const ContactList* contacts = nullptr);
  ~Dem();
  Dem(const Dem&) = delete;
  Dem& operator=(const Dem&) = delete;

  double dt() const { return dt_; }
  double time() const { return t_; }
  std::size_t size() const;

  void set_velocity(std::size_t i, const Vec3& v);
  /// Prescribed displacement u(t) [m] of the given fixed particles (the
  /// others stay put); the function is called once per step.
  void drive(std::vector<std::uint32_t> particles, std::function<Vec3(double)> displacement);

  /// Freeze the contact network (bonded contacts, PulseOptions::unilateral =
  /// false): the pairs touching now stay in contact at any overlap, with the
  /// linear law continued through zero overlap; no other pair exerts a force.
  /// Throws std::invalid_argument for Hertz contacts or with reference_forces.
  void bond_contacts();

  /// One velocity Verlet step of length tau (see the header comment).
  /// [in]  tau: the step [s], 0 < tau <= dt; record: also evaluate the
  ///       recorded quantities at the end of the step.
  /// [in]  the state at time(): displacements, velocities, springs, and the
  ///       forces of the last evaluation (at time()).
  /// [out] the state at time() + tau, the forces there, time() += tau; the
  ///       Verlet list rebuilt if a particle moved more than skin/2 since the
  ///       last build (never for bonded contacts).  With record:
  ///       potential_energy(), sigma_zz(), sigma_xz() and, from the
  ///       force loop, the layer sums (take_layer_sums) of t + tau.
  ///       Without record those keep the values of the last recorded step.
  void advance(double tau, bool record = false);
  /// Advance to time t_end with regular steps of dt (the last one shortened).
  void run_to(double t_end);

  Vec3 displacement(std::size_t i) const;
  Vec3 velocity(std::size_t i) const;
  Vec3 angular_velocity(std::size_t i) const;
  Vec3 force(std::size_t i) const;
  Vec3 torque(std::size_t i) const;
  /// Evaluated at the end of the last advance(..., record = true) (or at construction).
  double potential_energy() const;
  double kinetic_energy() const;   ///< mobile particles, translation + rotation [J]
  double source_work() const;      ///< work done by the driven particles since t = 0 [J]
  /// Layer stress of the last recorded evaluation [Pa], [n_layers] (analyse_structure convention).
  const std::vector<double>& sigma_zz() const;
  const std::vector<double>& sigma_xz() const;
  /// The layer sums of the last advance(..., true) if the force loop formed
  /// them (layers stored in order) and nothing changed the state since: swapped
  /// into `sums`, returns true, once.  Otherwise false (sum them from
  /// displacement() and velocity()).
  bool take_layer_sums(LayerSums& sums);
  /// The layer sums of the current state, summed here.
  void sum_layers(LayerSums& sums) const;
  /// Layer of every particle (as in the packing).
  const std::vector<int>& layers() const;
  std::int64_t opened() const;     ///< contact openings since construction
  std::int64_t closed() const;     ///< contact closings since construction
  std::int64_t clapping_contacts() const;
  std::int64_t touching() const;   ///< touching pairs at the last evaluation
  long force_evaluations() const;
  long rebuilds() const;
  /// The contacts exerting a force now, with their forces (bonded: the frozen
  /// pairs, the linear law continued; pulse/snapshot.cpp).
  ContactNetwork contact_network() const;
  /// Copy of the packing with the current displacements (springs in `contacts` if given).
  Packing packing(ContactList* contacts = nullptr) const;

  /// The state (opaque; src/pulse/state.hpp).
  struct Impl;

 private:
  Impl* impl_;
  double dt_, t_ = 0.0;
};

}  // namespace grainwave
