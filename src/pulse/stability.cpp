#include "grainwave/pulse/stability.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "grainwave/contact/geometry.hpp"
#include "grainwave/contact/stiffness.hpp"

namespace grainwave {

double omega_max_estimate(const Packing& p, const ContactLaw& law, const ContactList& cl) {
  const std::size_t n = p.size();
  const bool rot = law.tangential;
  const int per = rot ? 6 : 3;
  std::vector<double> rowsum(n * per, 0.0);
  // DOF order per contact: u_i (0-2), th_i (3-5), u_j (6-8), th_j (9-11); the
  // contact's local stiffness of contact/stiffness.hpp, prestress by modulus.
  ContactBlocks blk;
  for (const Pair& pr : cl.pairs) {
    if (!contact_blocks(p, law, pr, 1.0, blk)) continue;
    const std::uint32_t i = pr.i, j = pr.j;
    const Eigen::Matrix<double, 12, 12> K = blk.local(p.radius[i], p.radius[j]);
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
  for_each_touching(p, cl, [&](std::size_t, std::uint32_t, std::uint32_t, const ContactGeometry& g) {
    dsum += g.delta;
    ++nc;
  });
  if (nm == 0 || nc == 0) throw std::invalid_argument("contact duration: the packing has no mobile particle or no contact");
  return law.contact_duration(msum / nm, dsum / nc);
}

}  // namespace grainwave
