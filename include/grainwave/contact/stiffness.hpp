#pragma once
// Dynamical matrix of a packing (docs/theory.md section 4): sparse stiffness K and
// mass M for small displacements u_i and rotations th_i around the current
// state, all contacts sticking.  For one contact with normal n, distance r,
// normal stiffness k_n, normal force f_n and tangential stiffness k_t,
//   D = (u_j - u_i) - (a_i th_i + a_j th_j) x n,
//   E = 1/2 k_n (n.D)^2 + 1/2 k_t |P D|^2 - f_n/(2 r) |P (u_j - u_i)|^2,
//   P = I - n n^T.
// The last (prestress) term is switchable.  Fixed particles are removed
// (Dirichlet); particles flagged as excluded (rattlers) get no DOF.
#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <cstdint>
#include <vector>

#include "grainwave/contact/list.hpp"

namespace grainwave {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/// Which particle and component each row of K is.
struct DofMap {
  int dofs_per_particle = 3;        ///< 3 (translations) or 6 (translations, then rotations)
  std::vector<int> first_dof;       ///< first row of particle i, or -1 (fixed or excluded), shape (N)
  std::vector<std::uint32_t> particle;  ///< particle of each row, shape (ndof)
  std::vector<std::uint8_t> component;  ///< 0..2 = u_x,u_y,u_z; 3..5 = th_x,th_y,th_z, shape (ndof)
  std::size_t size() const { return particle.size(); }
};

/// Blocks of one contact's stiffness, in the order (u_i, th_i, u_j, th_j).
/// With D = (u_j - u_i) + a_i N th_i + a_j N th_j (N th = n x th), the energy
/// 1/2 D.S D - f_n/(2r) |P (u_j - u_i)|^2, S = k_n nn + k_t P; S N = k_t N and
/// N^T S N = k_t P give
///   (u_x, u_y) = s_x s_y (S + G),  (u_x, th_y) = s_x a_y k_t N,
///   (th_x, u_y) = s_y a_x k_t N^T, (th_x, th_y) = a_x a_y k_t P,
///   s_i = -1, s_j = +1, G = -(f_n/r) P  (uu = S + G below).
struct ContactBlocks {
  Eigen::Matrix3d uu, N, P;
  double kt = 0.0;  ///< k_t with tangential springs, else 0
  /// The 12 x 12 local matrix (u_i, th_i, u_j, th_j) for radii a_i, a_j.
  Eigen::Matrix<double, 12, 12> local(double a_i, double a_j) const;
};

/// The blocks of pair `pair` at the packing's current positions, the
/// prestress term G multiplied by `prestress` (1 exact, 0 none); false if the
/// pair does not touch.
bool contact_blocks(const Packing& p, const ContactLaw& law, const Pair& pair, double prestress, ContactBlocks& b);

/// DOFs of all mobile particles not flagged in `exclude` (may be empty),
/// numbered in particle order (particles are stored layer by layer, so K is
/// banded).
DofMap make_dof_map(const Packing& p, bool rotations, const std::vector<std::uint8_t>& exclude = {});

/// Stiffness matrix K [N/m, N/rad, N m/rad] in the DOF map's order; symmetric,
/// both triangles stored.  Uses the touching pairs of `contacts` at the
/// packing's current positions.
SparseMatrix assemble_stiffness(const Packing& p, const ContactLaw& law, const ContactList& contacts,
                                const DofMap& dofs, bool prestress = true);

/// Assembles K repeatedly on a fixed sparsity pattern: every candidate pair
/// of the contact list gets its blocks in the pattern (zero while it does not
/// touch), so a sparse factorisation can reuse its symbolic analysis until the
/// contact list is rebuilt.  assemble() only refills the values, in
/// parallel over fixed chunks of `particles_per_chunk` particles (each fills
/// the columns of K of its particles); every entry is summed over the pairs
/// in the contact list's order, so K has the same bits for any thread count
/// and any chunk size.
class StiffnessAssembler {
 public:
  /// Particles per chunk by default: large, so that few pairs lie between
  /// two chunks (their blocks are computed in both).
  static constexpr std::size_t kParticlesPerChunk = 1024;
  StiffnessAssembler(const Packing& p, const ContactList& contacts, const DofMap& dofs,
                     std::size_t particles_per_chunk = kParticlesPerChunk);
  /// K at the packing's current positions; the contact list must be the one
  /// (same pairs) the assembler was built with.
  const SparseMatrix& assemble(const Packing& p, const ContactLaw& law, const ContactList& contacts,
                               bool prestress = true) {
    return assemble_scaled(p, law, contacts, prestress ? 1.0 : 0.0);
  }
  /// The prestress term multiplied by `prestress_scale` (1 exact, 0 none;
  /// -1 turns it into a positive transverse stiffness f_n/r, which the
  /// relaxation uses as a physically scaled regulariser).
  const SparseMatrix& assemble_scaled(const Packing& p, const ContactLaw& law, const ContactList& contacts,
                                      double prestress_scale);
  const SparseMatrix& matrix() const { return K_; }
  std::size_t pairs() const { return pairs_; }
  /// Per pair c of the contact list: the positions in matrix()'s value array
  /// of its (2q)^2 entries, index c (2q)^2 + (a q + r) 2q + (b q + s) for row
  /// DOF r of particle a and column DOF s of particle b (a, b = 0 for i, 1
  /// for j); -1 where a DOF is removed.
  const std::vector<int>& pair_positions() const { return index_; }

 private:
  /// K_'s pattern (values zero): every entry a pair's blocks touch and every diagonal entry.
  void build_pattern(const Packing& p, const ContactList& cl, const DofMap& dofs);
  /// Adds pair c's blocks to the columns of K that belong to particle chunk `chunk`.
  void add_pair_columns(const Packing& p, const Pair& pr, std::size_t c, const ContactBlocks& blk, std::size_t chunk,
                        double* val) const;

  const DofMap* dofs_;
  SparseMatrix K_;
  std::size_t pairs_ = 0;
  std::vector<int> index_;  ///< per pair: (2q)^2 positions in K_'s value array, -1 for removed DOFs
  std::size_t chunk_particles_;             ///< particles per chunk (fixed at construction)
  std::vector<std::size_t> chunk_start_;    ///< pairs of particle chunk k: chunk_pairs_[chunk_start_[k] .. chunk_start_[k+1])
  std::vector<std::uint32_t> chunk_pairs_;  ///< pair indices, ascending within each chunk
};

/// Diagonal mass matrix (m, m, m, I, I, I per particle) [kg, kg m^2], shape (ndof).
Eigen::VectorXd mass_diagonal(const Packing& p, const DofMap& dofs);

/// Gershgorin bound of the largest eigenvalue of M^-1/2 K M^-1/2 [rad^2/s^2]:
/// max over rows r of sum_c |K_rc| / sqrt(m_r m_c), summed column by column
/// (one fixed order, so every caller gets the same bits).  `m` is the mass
/// diagonal of mass_diagonal().
double gershgorin_bound(const SparseMatrix& K, const Eigen::VectorXd& m);

/// sqrt(gershgorin_bound) / (2 pi): an upper bound of the highest normal-mode
/// frequency [Hz].
double frequency_bound_hz(const SparseMatrix& K, const Eigen::VectorXd& m);

}  // namespace grainwave
