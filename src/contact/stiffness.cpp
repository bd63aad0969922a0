#include "grainwave/contact/stiffness.hpp"

#include "grainwave/contact/geometry.hpp"
#include "grainwave/util/threads.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace grainwave {

DofMap make_dof_map(const Packing& p, bool rotations, const std::vector<std::uint8_t>& exclude) {
  DofMap m;
  m.dofs_per_particle = rotations ? 6 : 3;
  m.first_dof.assign(p.size(), -1);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i] || (!exclude.empty() && exclude[i])) continue;
    m.first_dof[i] = int(m.particle.size());
    for (int c = 0; c < m.dofs_per_particle; ++c) {
      m.particle.push_back(std::uint32_t(i));
      m.component.push_back(std::uint8_t(c));
    }
  }
  return m;
}

namespace {

Eigen::Matrix3d cross_matrix(const Vec3& n) {
  Eigen::Matrix3d N;
  N << 0, -n.z(), n.y(), n.z(), 0, -n.x(), -n.y(), n.x(), 0;
  return N;  // N th = n x th
}

}  // namespace

bool contact_blocks(const Packing& p, const ContactLaw& law, const Pair& pr, double prestress, ContactBlocks& b) {
  ContactGeometry geo;
  if (!touching_geometry(p, pr.i, pr.j, geo)) return false;
  const double r = geo.r;
  const Vec3& n = geo.n;
  const NormalResponse nr = law.normal_response(geo.delta);
  const Eigen::Matrix3d nn = n * n.transpose();
  b.P = Eigen::Matrix3d::Identity() - nn;
  b.kt = law.tangential ? law.k_t : 0.0;
  const double g = -prestress * nr.force / r;
  b.uu = nr.stiffness * nn + (b.kt + g) * b.P;
  b.N = cross_matrix(n);
  return true;
}

Eigen::Matrix<double, 12, 12> ContactBlocks::local(double a_i, double a_j) const {
  Eigen::Matrix<double, 12, 12> K = Eigen::Matrix<double, 12, 12>::Zero();
  const double sign[2] = {-1.0, 1.0}, a[2] = {a_i, a_j};
  for (int x = 0; x < 2; ++x)
    for (int y = 0; y < 2; ++y) {
      K.block<3, 3>(6 * x, 6 * y) = sign[x] * sign[y] * uu;
      if (kt == 0.0) continue;
      K.block<3, 3>(6 * x, 6 * y + 3) = sign[x] * a[y] * kt * N;
      K.block<3, 3>(6 * x + 3, 6 * y) = sign[y] * a[x] * kt * N.transpose();
      K.block<3, 3>(6 * x + 3, 6 * y + 3) = a[x] * a[y] * kt * P;
    }
  return K;
}

StiffnessAssembler::StiffnessAssembler(const Packing& p, const ContactList& cl, const DofMap& dofs,
                                       std::size_t particles_per_chunk)
    : dofs_(&dofs), pairs_(cl.size()), chunk_particles_(std::max<std::size_t>(1, particles_per_chunk)) {
  const int q = dofs.dofs_per_particle;
  const int w = 2 * q;  // local DOFs of one pair
  // f(e, row, col) for every entry of every pair, e its place in index_.
  auto for_each_entry = [&](auto&& f) {
    for (std::size_t c = 0; c < cl.size(); ++c) {
      const int first[2] = {dofs.first_dof[cl.pairs[c].i], dofs.first_dof[cl.pairs[c].j]};
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b)
          if (first[a] >= 0 && first[b] >= 0)
            for (int r = 0; r < q; ++r)
              for (int s = 0; s < q; ++s) f(c * w * w + (a * q + r) * w + (b * q + s), first[a] + r, first[b] + s);
    }
  };
  build_pattern(p, cl, dofs);
  index_.assign(cl.size() * w * w, -1);
  const int* outer = K_.outerIndexPtr();
  const int* inner = K_.innerIndexPtr();
  auto position = [&](int row, int col) {
    const int* lo = inner + outer[col];
    const int* hi = inner + outer[col + 1];
    return int(std::lower_bound(lo, hi, row) - inner);
  };
  for_each_entry([&](std::size_t e, int row, int col) { index_[e] = position(row, col); });
  // The pairs touching each chunk of particles, in the contact list's order
  // (a pair's entries lie in the columns of its two particles).
  const std::size_t chunks = (p.size() + chunk_particles_ - 1) / chunk_particles_;
  chunk_start_.assign(chunks + 1, 0);
  auto chunk_of = [this](std::uint32_t i) { return std::size_t(i) / chunk_particles_; };
  for (const Pair& pr : cl.pairs) {
    ++chunk_start_[chunk_of(pr.i) + 1];
    if (chunk_of(pr.j) != chunk_of(pr.i)) ++chunk_start_[chunk_of(pr.j) + 1];
  }
  for (std::size_t k = 0; k < chunks; ++k) chunk_start_[k + 1] += chunk_start_[k];
  chunk_pairs_.resize(chunk_start_.back());
  std::vector<std::size_t> fill(chunk_start_.begin(), chunk_start_.end() - 1);
  for (std::size_t c = 0; c < cl.size(); ++c) {
    const Pair& pr = cl.pairs[c];
    chunk_pairs_[fill[chunk_of(pr.i)]++] = std::uint32_t(c);
    if (chunk_of(pr.j) != chunk_of(pr.i)) chunk_pairs_[fill[chunk_of(pr.j)]++] = std::uint32_t(c);
  }
}

// The pattern written directly in compressed form (no triplets: at a million
// particles they and setFromTriplets' copy cost several GB): the entries
// for_each_entry visits plus every diagonal entry.  The columns of particle
// P hold the q x q blocks of the particles coupled to it, in increasing row
// order: P itself when it is in a pair (with a mobile or a fixed partner),
// and every partner with DOFs; a particle in no pair keeps its diagonal only.
void StiffnessAssembler::build_pattern(const Packing& p, const ContactList& cl, const DofMap& dofs) {
  const int q = dofs.dofs_per_particle;
  const std::size_t np = p.size();
  std::vector<std::uint32_t> start(np + 1, 0);
  std::vector<std::uint8_t> in_pair(np, 0);
  for (const Pair& pr : cl.pairs) {
    const int fi = dofs.first_dof[pr.i], fj = dofs.first_dof[pr.j];
    if (fi >= 0) in_pair[pr.i] = 1;
    if (fj >= 0) in_pair[pr.j] = 1;
    if (fi >= 0 && fj >= 0) ++start[pr.i + 1], ++start[pr.j + 1];
  }
  for (std::size_t k = 0; k < np; ++k) start[k + 1] += start[k];
  std::vector<int> blocks(start[np]);  // first row of each coupled partner, per particle
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (const Pair& pr : cl.pairs) {
      const int fi = dofs.first_dof[pr.i], fj = dofs.first_dof[pr.j];
      if (fi >= 0 && fj >= 0) blocks[fill[pr.i]++] = fj, blocks[fill[pr.j]++] = fi;
    }
  }
  // Row blocks of each particle: its partners and itself, sorted, once each.
  std::vector<std::uint32_t> count(np, 0);
  std::size_t nnz = 0;
  for (std::size_t i = 0; i < np; ++i) {
    if (dofs.first_dof[i] < 0) continue;
    int* b = blocks.data() + start[i];
    int* e = blocks.data() + start[i + 1];
    std::sort(b, e);
    count[i] = std::uint32_t(std::unique(b, e) - b);
    nnz += in_pair[i] ? std::size_t(q) * q * (count[i] + 1) : std::size_t(q);
  }
  const int n = int(dofs.size());
  K_.resize(n, n);
  K_.resizeNonZeros(Eigen::Index(nnz));
  int* outer = K_.outerIndexPtr();
  int* inner = K_.innerIndexPtr();
  std::fill(K_.valuePtr(), K_.valuePtr() + nnz, 0.0);
  outer[0] = 0;
  for (int col = 0; col < n; ++col) {
    const std::uint32_t i = dofs.particle[std::size_t(col)];
    const int own = dofs.first_dof[i];
    int k = outer[col];
    if (!in_pair[i]) {
      inner[k++] = col;
    } else {
      const int* b = blocks.data() + start[i];
      const int* e = b + count[i];
      bool own_done = false;
      for (;; ++b) {
        const bool partner = b != e;
        if (!own_done && (!partner || own < *b)) {
          for (int r = 0; r < q; ++r) inner[k++] = own + r;
          own_done = true;
        }
        if (!partner) break;
        for (int r = 0; r < q; ++r) inner[k++] = *b + r;
      }
    }
    outer[col + 1] = k;
  }
}

namespace {
constexpr std::size_t kEveryColumn = std::size_t(-1);  ///< add_pair_columns: no chunk, all columns
}  // namespace

// In fixed chunks of particles (util/threads.hpp): each chunk fills the
// columns of K of its particles, adding its pairs in the contact list's
// order (a pair between two chunks is computed in both).  Every entry of K is
// therefore the sum of the same terms in the same order as one loop over
// the pairs would make it, for any thread count.
const SparseMatrix& StiffnessAssembler::assemble_scaled(const Packing& p, const ContactLaw& law,
                                                        const ContactList& cl, double prestress) {
  if (cl.size() != pairs_) throw std::logic_error("StiffnessAssembler: contact list changed since construction");
  double* val = K_.valuePtr();
  std::fill(val, val + K_.nonZeros(), 0.0);
  const long chunks = long(chunk_start_.size()) - 1;
  if (chunks <= 1 || threads() <= 1 || omp_in_parallel()) {
    // On one thread the one loop over the pairs: the same sums in the same
    // order, without the chunks' bookkeeping.
    ContactBlocks blk;
    for (std::size_t c = 0; c < pairs_; ++c)
      if (contact_blocks(p, law, cl.pairs[c], prestress, blk)) add_pair_columns(p, cl.pairs[c], c, blk, kEveryColumn, val);
    return K_;
  }
  parallel_chunks(chunks, 1, [&](long begin, long end) {
    ContactBlocks blk;
    for (long k = begin; k < end; ++k)
      for (std::size_t e = chunk_start_[std::size_t(k)]; e < chunk_start_[std::size_t(k) + 1]; ++e) {
        const std::size_t c = chunk_pairs_[e];
        if (contact_blocks(p, law, cl.pairs[c], prestress, blk)) add_pair_columns(p, cl.pairs[c], c, blk, std::size_t(k), val);
      }
  });
  return K_;
}

// chunk == kEveryColumn: every column (the one-thread loop).
void StiffnessAssembler::add_pair_columns(const Packing& p, const Pair& pr, std::size_t c, const ContactBlocks& blk,
                                          std::size_t chunk, double* val) const {
  const int q = dofs_->dofs_per_particle;
  const int w = 2 * q;
  const double sign[2] = {-1.0, 1.0};
  const double a[2] = {p.radius[pr.i], p.radius[pr.j]};
  const std::uint32_t particle[2] = {pr.i, pr.j};
  const int* idx = index_.data() + c * w * w;
  for (int y = 0; y < 2; ++y) {
    if (chunk != kEveryColumn && particle[y] / chunk_particles_ != chunk) continue;  // another chunk's columns
    for (int x = 0; x < 2; ++x) {
      const int* base = idx + (x * q) * w + y * q;  // row block x, column block y
      if (base[0] < 0) continue;
      const double s = sign[x] * sign[y];
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) val[base[r * w + k]] += s * blk.uu(r, k);
      if (q == 6 && blk.kt != 0.0) {
        const double ut = sign[x] * a[y] * blk.kt;  // (u_x, th_y) = s_x a_y k_t N
        const double tu = sign[y] * a[x] * blk.kt;  // (th_x, u_y) = (u_y, th_x)^T = s_y a_x k_t N^T
        const double tt = a[x] * a[y] * blk.kt;
        for (int r = 0; r < 3; ++r)
          for (int k = 0; k < 3; ++k) {
            val[base[r * w + 3 + k]] += ut * blk.N(r, k);
            val[base[(3 + r) * w + k]] += tu * blk.N(k, r);
            val[base[(3 + r) * w + 3 + k]] += tt * blk.P(r, k);
          }
      }
    }
  }
}

SparseMatrix assemble_stiffness(const Packing& p, const ContactLaw& law, const ContactList& cl, const DofMap& dofs,
                                bool prestress) {
  StiffnessAssembler a(p, cl, dofs);
  return a.assemble(p, law, cl, prestress);
}

Eigen::VectorXd mass_diagonal(const Packing& p, const DofMap& dofs) {
  Eigen::VectorXd m(dofs.size());
  for (std::size_t r = 0; r < dofs.size(); ++r)
    m[r] = dofs.component[r] < 3 ? p.mass[dofs.particle[r]] : p.inertia[dofs.particle[r]];
  return m;
}

double gershgorin_bound(const SparseMatrix& K, const Eigen::VectorXd& m) {
  if (K.rows() != m.size() || K.cols() != m.size())
    throw std::invalid_argument("gershgorin_bound: K and the mass diagonal must have the same size");
  const Eigen::VectorXd s = m.cwiseSqrt().cwiseInverse();
  Eigen::VectorXd row = Eigen::VectorXd::Zero(K.rows());
  for (int c = 0; c < K.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(K, c); it; ++it) row[it.row()] += std::abs(it.value() * (s[it.row()] * s[c]));
  return K.rows() ? row.maxCoeff() : 0.0;
}

double frequency_bound_hz(const SparseMatrix& K, const Eigen::VectorXd& m) {
  return std::sqrt(gershgorin_bound(K, m)) / (2 * std::numbers::pi);
}

}  // namespace grainwave
