#pragma once
// Private to src/pulse: the integrator state Dem::Impl, structure of arrays.
// Its methods are split by kernel: integrator.cpp (set-up, pair tables,
// rebuilds, the step), forces/frictionless.cpp, forces/tangential.cpp and
// forces/reference.cpp (the force loops).
#include <cstdint>
#include <functional>
#include <vector>

#include "grainwave/contact/list.hpp"
#include "grainwave/pulse/integrator.hpp"
#include "grainwave/util/simd.hpp"

namespace grainwave {

/// Result of one pair of the frictionless loop: the force on j and the z
/// component of the separation, in one 32-byte record (f_x, f_z, f_y, r_z),
/// so that the sum per particle loads a pair with two 16-byte loads (or one
/// 32-byte load) and forms the virials 1/2 f_z r_z, 1/2 f_x r_z there.
struct alignas(32) PairOut {
  double fx, fz;  // [N]
  double fy;      // [N]
  double rz;      // [m]
};

/// Per particle.
struct ParticleArrays {
  std::vector<double> ux, uy, uz, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz;
  std::vector<double> inv_m, inv_I, move;  // move = 1 mobile, 0 fixed
  std::vector<double> ubx, uby, ubz;       // displacement at the last list build
  std::vector<double> virial_zz, virial_xz;  // per particle sum of 1/2 f_z r_z, 1/2 f_x r_z [N m]
};

/// Per pair of the Verlet list (sorted by i), and the index lists of the
/// frictionless loop.
struct PairTable {
  std::vector<std::uint32_t> pi, pj;
  std::vector<double> d0x, d0y, d0z, rsum, ai, aj;
  std::vector<int> li, lj;
  std::vector<double> xix, xiy, xiz;
  std::vector<double> dist, inv_dist;  // per pair: r and 1/r of the current evaluation [m], [1/m], [m + 8]
  std::vector<std::size_t> runs;  // start of the pairs of each particle i (pairs sorted by i), plus the end
  std::vector<PairOut> pout;             // per pair: force on j [N], r_z [m]
  std::vector<std::uint32_t> istart;     // pairs [istart[p], istart[p+1]) have i = p, [n + 1]
  std::vector<std::uint32_t> jstart, jlist;  // pairs jlist[jstart[p] .. jstart[p+1]) have j = p
  std::size_t block_lag = 0;  // the largest block(j) - block(i) of the pairs (forces/blocks.hpp)
};

/// One 32-byte row of the per pair results of the frictional loop.
struct alignas(32) PairRow {
  double x, y, z, w;
};

/// Per pair results of the frictional loop (forces/tangential.cpp), three
/// rows per pair, so that the sum per particle loads two rows per pair:
/// as j g and tj, as i g and ti.  Zero for pairs not touching.
struct FrictionPairs {
  std::vector<PairRow> g;   // force on j [N], 1/2 f_z r_z [N m]
  std::vector<PairRow> tj;  // torque on j [N m], 1/2 f_x r_z [N m]
  std::vector<PairRow> ti;  // torque on i [N m], 1/2 f_x r_z [N m]
};

/// Touching state of the pairs and the clapping counters.
struct ContactFlags {
  std::vector<std::uint8_t> touch, ever;
  std::vector<double> now_d, told_d;     // touching flag of this / the last evaluation as 0.0 or 1.0
  bool told_valid = false;               // told_d mirrors touch
  // bonded contacts: 1.0 for the pairs frozen in contact, else 0.0
  bool bonded = false;
  std::vector<double> bond;
  std::int64_t opened = 0, closed = 0;
};

/// rows[4 q .. 4 q + 3] = (s_q x_q, s_q y_q, s_q z_q, 0) for q in [q0, q1)
/// (s_q = 1 without scale): the 32-byte particle rows of the wide force
/// loops.  Element by element, compiled for several instruction sets
/// (integrator.cpp).
void pack_rows4(const double* x, const double* y, const double* z, const double* scale, double* rows, long q0,
                long q1);

struct Dem::Impl : ParticleArrays, PairTable, ContactFlags, FrictionPairs {
  Impl(const Packing& packing, const ContactLaw& contact_law, ContactList list)
      : p(packing), law(contact_law), cl(std::move(list)) {}
  Packing p;
  ContactLaw law;
  ContactList cl;
  bool reference = false;
  std::size_t n = 0;
  int n_layers = 0;
  double inv_volume = 0.0;

  // results of the last evaluation
  double energy = 0.0, normal_force_sum = 0.0;
  std::int64_t contacts = 0, sliding = 0;
  std::vector<double> szz, sxz;
  long evaluations = 0, rebuilds = 0;
  // driven particles
  std::vector<std::uint32_t> driven;
  std::function<Vec3(double)> drive_u;
  double work = 0.0;

  // layer sums of u_z, u_x, v_z, v_x [n_layers] and the kinetic energy, from
  // the last recorded frictionless evaluation (valid while rec_sums_valid)
  LayerSums lsum;
  double kin_rec = 0.0;
  bool rec_sums_valid = false;
  bool lsums_valid = false;  // lsum holds the sums (false once taken)
  std::vector<std::uint32_t> layer_begin;  // particles of layer l: [layer_begin[l], layer_begin[l+1]) when sorted
  bool layers_sorted = false;
  bool want_totals = false;  // frictionless loop: also count contacts and sum f_n (dem_forces)

  /// The particle arrays from the packing (displacements, masses of the
  /// mobile particles; velocities from `rates` if given), zero forces.
  void init_particles(const SpringRates* rates = nullptr);
  void load_pairs();
  void rebuild();
  void sync_packing();
  void setup_layers();
  /// Forces at the current positions.  kick > 0: the frictionless loop also
  /// applies the half kick v += F/m kick and returns true (else the caller kicks).
  bool evaluate(double tau, bool record, double kick = 0.0);
  /// The first half kick and the drift of a step of length tau (integrator.cpp).
  double first_half(double tau);
  void angular_kick(long begin, long end, double h);  // w += T/I h of the particles [begin, end)
  // forces/frictionless.cpp
  void evaluate_frictionless(bool record, double kick);
  template <NormalModel M, bool Rec, bool Bond>
  void kernel_frictionless(double kick);
  void record_sums();  // layer stress, layer sums and kinetic energy from virial_zz/xz and the state
  std::vector<double> u4_store;
  const double* pack_u4();  // rows (u_x, u_y, u_z, 0), 32-byte aligned
  /// The touching flags of the pairs [c0, c1) of block b from now_d, and
  /// the block's openings and closings in block_flags[2 b] and [2 b + 1]:
  /// in pass 1, right after the pair pass of a block in which some pair
  /// opened or closed (its flags still in cache).
  void update_block_flags(std::size_t b, std::size_t c0, std::size_t c1);
  /// After an evaluation in which some pair opened or closed: the blocks'
  /// counts into the clapping counters, in block order; now_d and told_d
  /// swap.
  void finish_flags();
  std::vector<std::int64_t> block_flags;  // 2 per block, zero where no flag changed
  /// Per block of forces/blocks.hpp kBlock particles: results of the pair
  /// pass (energy, changes of the touching flags, normal force sum, contacts,
  /// sliding contacts), summed in block order.
  std::vector<double> block_sums;
  // forces/tangential.cpp
  void evaluate_tangential(double tau, bool record, double kick);
  template <NormalModel M, bool Rec, bool Bond>
  void kernel_tangential(double tau, double kick);
  void layer_stress_from_virials();  // szz, sxz from virial_zz/xz
  void pack_rows();  // row_u4, row_v4, row_w4: rows (x, y, z, 0) of u, v and a w (a the radius), 32-byte aligned
  std::vector<double> rows_store;
  const double* row_u4 = nullptr;
  const double* row_v4 = nullptr;
  const double* row_w4 = nullptr;
  void record_tangential();  // layer stress, layer sums (as Dem::sum_layers) and kinetic energy
  // forces/reference.cpp
  void reference_kernel(double tau, bool record);
  double kinetic() const;
  double kinetic_vectorised() const;  // one vectorised loop: the frictionless records' sum (other bits than kinetic())
};

}  // namespace grainwave
