#include "grainwave/crosscheck/modal.hpp"

#include "grainwave/contact/geometry.hpp"
#include "grainwave/contact/virial.hpp"

#include <cmath>
#include <stdexcept>

namespace grainwave {

ModalResponse modal_pulse_response(const Packing& p, const ContactLaw& law, const ContactList& cl, const DofMap& dofs,
                                   const Modes& md, const SourceOptions& src, double duration, double interval) {
  if (law.tangential) throw std::invalid_argument("modal_pulse_response: frictionless contacts only (3 DOFs per particle)");
  if (dofs.dofs_per_particle != 3) throw std::invalid_argument("modal_pulse_response: needs a 3-DOF map");
  const Eigen::Index n = Eigen::Index(dofs.size());
  if (md.vectors.rows() != n || md.vectors.cols() != n)
    throw std::invalid_argument("modal_pulse_response: needs all " + std::to_string(n) +
                                " modes with vectors (a full spectrum: solver dense or banded)");
  if (src.kind != SourceKind::velocity_pulse)
    throw std::invalid_argument("modal_pulse_response: only the velocity pulse has a closed-form modal response here");
  if (!(interval > 0) || !(duration >= interval)) throw std::invalid_argument("modal_pulse_response: need 0 < interval <= duration");

  const int L = p.nz + 2;
  const Eigen::VectorXd m = mass_diagonal(p, dofs);
  // Initial velocity of the source layer.
  Eigen::VectorXd v0 = Eigen::VectorXd::Zero(n);
  const int comp = component(src.polarisation);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.layer[i] == src.layer && dofs.first_dof[i] >= 0) v0[dofs.first_dof[i] + comp] = src.velocity;
  const Eigen::VectorXd a = md.vectors.transpose() * (m.asDiagonal() * v0);  // modal amplitudes [kg^1/2 m/s]

  // Linear maps from u to the recorded layer quantities, dense [L x n].
  Eigen::MatrixXd Jzz = Eigen::MatrixXd::Zero(L, n), Jxz = Eigen::MatrixXd::Zero(L, n);
  Eigen::MatrixXd Mz = Eigen::MatrixXd::Zero(L, n), Mx = Eigen::MatrixXd::Zero(L, n);
  std::vector<int> layer_count(L, 0);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.layer[i] >= 0 && p.layer[i] < L) ++layer_count[p.layer[i]];
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int d = dofs.first_dof[i];
    if (d < 0) continue;
    Mz(p.layer[i], d + 2) += 1.0 / layer_count[p.layer[i]];
    Mx(p.layer[i], d + 0) += 1.0 / layer_count[p.layer[i]];
  }
  const double volume = p.box.lx * p.box.ly * p.layer_spacing;
  LayerVirial s0{std::vector<double>(L, 0.0), std::vector<double>(L, 0.0)};
  ContactBlocks blk;
  for_each_touching(p, cl, [&](std::size_t c, std::uint32_t i, std::uint32_t j, const ContactGeometry& g) {
    const NormalResponse nr = law.normal_response(g.delta);
    const Vec3 f = nr.force * g.n;
    add_contact_virial(p, i, j, g.d, f, volume, s0);
    // d(f_a r_b)/d(du) for (a, b) = (z, z) and (x, z): row vectors over du;
    // df/du = -(k_n nn - (f_n/r) P), the contact's uu block with the sign of (j, i).
    contact_blocks(p, law, cl.pairs[c], 1.0, blk);
    const Eigen::Matrix3d dfdu = -blk.uu;
    Eigen::RowVector3d gzz = g.d.z() * dfdu.row(2);
    gzz(2) += f.z();
    Eigen::RowVector3d gxz = g.d.z() * dfdu.row(0);
    gxz(2) += f.x();
    for (auto k : {i, j}) {
      const int l = p.layer[k];
      if (l < 0 || l >= L) continue;
      for (auto [q, sign] : {std::pair{j, 1.0}, std::pair{i, -1.0}}) {
        const int d = dofs.first_dof[q];
        if (d < 0) continue;
        Jzz.block(l, d, 1, 3) += (0.5 * sign / volume) * gzz;
        Jxz.block(l, d, 1, 3) += (0.5 * sign / volume) * gxz;
      }
    }
  });
  const std::vector<double>& s0zz = s0.zz;
  const std::vector<double>& s0xz = s0.xz;
  // Project the maps on the modes once: layer signal(t) = static + (J Phi) q(t).
  const Eigen::MatrixXd Azz = Jzz * md.vectors, Axz = Jxz * md.vectors;
  const Eigen::MatrixXd Bz = Mz * md.vectors, Bx = Mx * md.vectors;

  ModalResponse out;
  out.n_layers = L;
  out.modes = int(n);
  out.n_samples = std::size_t(std::floor(duration / interval + 1e-9)) + 1;
  out.time.resize(out.n_samples);
  out.sigma_zz.resize(out.n_samples * L);
  out.sigma_xz.resize(out.n_samples * L);
  out.u_z.resize(out.n_samples * L);
  out.u_x.resize(out.n_samples * L);
  Eigen::VectorXd q(n);
  for (std::size_t s = 0; s < out.n_samples; ++s) {
    const double t = double(s) * interval;
    out.time[s] = t;
    for (Eigen::Index k = 0; k < n; ++k) {
      const double w2 = md.omega2[k];
      const double w = std::sqrt(std::abs(w2));
      q[k] = a[k] * (w * t > 1e-12 ? (w2 > 0 ? std::sin(w * t) / w : std::sinh(w * t) / w) : t);
    }
    const Eigen::VectorXd zz = Azz * q, xz = Axz * q, uz = Bz * q, ux = Bx * q;
    for (int l = 0; l < L; ++l) {
      out.sigma_zz[s * L + l] = s0zz[l] + zz[l];
      out.sigma_xz[s * L + l] = s0xz[l] + xz[l];
      out.u_z[s * L + l] = uz[l];
      out.u_x[s * L + l] = ux[l];
    }
  }
  return out;
}

}  // namespace grainwave
