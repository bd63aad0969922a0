#include "grainwave/pulse/stability.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace grainwave {

double omega_max_estimate(const Packing& p, const ContactLaw& law, const ContactList& cl) {
  const std::size_t n = p.size();
  const bool rot = law.tangential;
  const int per = rot ? 6 : 3;
  std::vector<double> rowsum(n * per, 0.0);
  // DOF order per contact: u_i (0-2), th_i (3-5), u_j (6-8), th_j (9-11).
  using Mat312 = Eigen::Matrix<double, 3, 12>;
  using Mat12 = Eigen::Matrix<double, 12, 12>;
  for (const Pair& pr : cl.pairs) {
    const std::uint32_t i = pr.i, j = pr.j;
    const Vec3 d = p.separation(i, j);
    const double r = d.norm();
    const double delta = p.radius[i] + p.radius[j] - r;
    if (delta <= 0.0) continue;
    const Vec3 nv = d / r;
    const NormalResponse nr = law.normal_response(delta);
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - nv * nv.transpose();
    Eigen::Matrix3d S = nr.stiffness * nv * nv.transpose();
    if (rot) S += law.k_t * P;
    const Eigen::Matrix3d G = -(nr.force / r) * P;
    Eigen::Matrix3d N;  // [n]x: D = u_j - u_i + [n]x (a_i th_i + a_j th_j)
    N << 0, -nv.z(), nv.y(), nv.z(), 0, -nv.x(), -nv.y(), nv.x(), 0;
    Mat312 B = Mat312::Zero();
    B.block<3, 3>(0, 0) = -Eigen::Matrix3d::Identity();
    B.block<3, 3>(0, 6) = Eigen::Matrix3d::Identity();
    const Mat312 Bt = B;
    if (rot) {
      B.block<3, 3>(0, 3) = p.radius[i] * N;
      B.block<3, 3>(0, 9) = p.radius[j] * N;
    }
    const Mat12 K = B.transpose() * S * B + Bt.transpose() * G * Bt;
    const std::uint32_t who[2] = {i, j};
    auto used = [&](int a) { return !p.fixed[who[a / 6]] && (rot || (a % 6) < 3); };
    auto mass_of = [&](int a) { return (a % 6) < 3 ? p.mass[who[a / 6]] : p.inertia[who[a / 6]]; };
    for (int a = 0; a < 12; ++a) {
      if (!used(a)) continue;
      double s = 0.0;
      for (int b = 0; b < 12; ++b)
        if (used(b)) s += std::abs(K(a, b)) / std::sqrt(mass_of(a) * mass_of(b));
      rowsum[std::size_t(who[a / 6]) * per + (a % 6)] += s;
    }
  }
  double m = 0.0;
  for (double s : rowsum) m = std::max(m, s);
  return std::sqrt(m);
}

double mean_contact_duration(const Packing& p, const ContactLaw& law, const ContactList& cl) {
  double msum = 0.0;
  std::size_t nm = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i]) {
      msum += p.mass[i];
      ++nm;
    }
  double dsum = 0.0;
  std::size_t nc = 0;
  for (const Pair& pr : cl.pairs) {
    const double delta = p.radius[pr.i] + p.radius[pr.j] - p.separation(pr.i, pr.j).norm();
    if (delta > 0.0) {
      dsum += delta;
      ++nc;
    }
  }
  if (nm == 0 || nc == 0) throw std::invalid_argument("contact duration: the packing has no mobile particle or no contact");
  return law.contact_duration(msum / nm, dsum / nc);
}

}  // namespace grainwave
