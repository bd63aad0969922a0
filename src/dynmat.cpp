#include "grainwave/dynmat.hpp"

#include <Eigen/Dense>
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

SparseMatrix assemble_stiffness(const Packing& p, const ContactLaw& law, const ContactList& cl,
                                const DofMap& dofs, bool prestress) {
  const bool rot = dofs.dofs_per_particle == 6;
  const int q = dofs.dofs_per_particle;
  std::vector<Eigen::Triplet<double, int>> t;
  t.reserve(cl.size() * (rot ? 4 * 36 : 4 * 9));
  for (std::size_t c = 0; c < cl.size(); ++c) {
    const auto [i, j] = cl.pairs[c];
    const Vec3 d = p.separation(i, j);
    const double r = d.norm();
    const double delta = p.radius[i] + p.radius[j] - r;
    if (delta <= 0.0) continue;
    const int di = dofs.first_dof[i], dj = dofs.first_dof[j];
    if (di < 0 && dj < 0) continue;
    const Vec3 n = d / r;
    const NormalResponse nr = law.normal_response(delta);
    const Eigen::Matrix3d nn = n * n.transpose();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - nn;
    const double kt = law.tangential ? law.k_t : 0.0;
    // Translational block: S + G, S = k_n nn + k_t P acting on D and the
    // prestress G = -(f_n/r) P acting on u_j - u_i only.
    const double g = prestress ? -nr.force / r : 0.0;
    const Eigen::Matrix3d Kuu = nr.stiffness * nn + (kt + g) * P;
    // With D = (u_j - u_i) + a_i N th_i + a_j N th_j (N th = n x th) and
    // S N = k_t N, N^T S N = k_t P, the blocks of B^T S B are
    //   (u_i, th_x) = -a_x k_t N,  (u_j, th_x) = +a_x k_t N,  (th_x, th_y) = a_x a_y k_t P.
    const int slot[2] = {di, dj};
    const double sign[2] = {-1.0, 1.0};
    const double a[2] = {p.radius[i], p.radius[j]};
    auto add = [&](int row0, int col0, const Eigen::Matrix3d& blk) {
      for (int r3 = 0; r3 < 3; ++r3)
        for (int c3 = 0; c3 < 3; ++c3)
          if (blk(r3, c3) != 0.0) t.emplace_back(row0 + r3, col0 + c3, blk(r3, c3));
    };
    for (int x = 0; x < 2; ++x) {
      if (slot[x] < 0) continue;
      for (int y = 0; y < 2; ++y) {
        if (slot[y] < 0) continue;
        add(slot[x], slot[y], (sign[x] * sign[y]) * Kuu);
        if (rot && kt != 0.0) {
          const Eigen::Matrix3d N = cross_matrix(n);
          // (u_x, th_y) and its transpose (th_y, u_x) = (u_x, th_y)^T.
          const Eigen::Matrix3d Kut = (sign[x] * a[y] * kt) * N;
          add(slot[x], slot[y] + 3, Kut);
          add(slot[y] + 3, slot[x], Kut.transpose());
          add(slot[x] + 3, slot[y] + 3, (a[x] * a[y] * kt) * P);
        }
      }
    }
  }
  SparseMatrix K(int(dofs.size()), int(dofs.size()));
  K.setFromTriplets(t.begin(), t.end());
  K.makeCompressed();
  return K;
}

Eigen::VectorXd mass_diagonal(const Packing& p, const DofMap& dofs) {
  Eigen::VectorXd m(dofs.size());
  for (std::size_t r = 0; r < dofs.size(); ++r)
    m[r] = dofs.component[r] < 3 ? p.mass[dofs.particle[r]] : p.inertia[dofs.particle[r]];
  return m;
}

}  // namespace grainwave
