#include "grainwave/statics/structure.hpp"

namespace grainwave {

int default_min_contacts(const ContactLaw& law) { return law.tangential ? 2 : 4; }

Structure analyse_structure(const Packing& p, const ContactLaw& law, ContactList& cl, int min_contacts) {
  Structure s;
  s.min_contacts = min_contacts >= 0 ? min_contacts : default_min_contacts(law);
  ForceField ff;
  compute_forces(p, law, cl, ff);
  const std::size_t n = p.size();
  s.contacts = ff.contacts;
  s.mean_contact_force = ff.mean_contact_force();
  s.max_force = max_mobile_force(p, ff);
  s.contacts_per_particle.assign(n, 0);
  for (std::size_t c = 0; c < cl.size(); ++c)
    if (cl.touching[c]) {
      ++s.contacts_per_particle[cl.pairs[c].i];
      ++s.contacts_per_particle[cl.pairs[c].j];
    }

  // Recursive rattler removal with a work list over the contact graph.
  std::vector<std::vector<std::uint32_t>> neighbours(n);
  for (std::size_t c = 0; c < cl.size(); ++c)
    if (cl.touching[c]) {
      neighbours[cl.pairs[c].i].push_back(cl.pairs[c].j);
      neighbours[cl.pairs[c].j].push_back(cl.pairs[c].i);
    }
  s.rattler.assign(n, 0);
  std::vector<int> count = s.contacts_per_particle;
  std::vector<std::uint32_t> work;
  for (std::size_t i = 0; i < n; ++i)
    if (!p.fixed[i] && count[i] < s.min_contacts) work.push_back(std::uint32_t(i));
  while (!work.empty()) {
    const std::uint32_t i = work.back();
    work.pop_back();
    if (s.rattler[i]) continue;
    s.rattler[i] = 1;
    for (std::uint32_t k : neighbours[i]) {
      if (s.rattler[k]) continue;
      if (--count[k] < s.min_contacts && !p.fixed[k]) work.push_back(k);
    }
  }
  std::size_t mobile = 0, backbone = 0;
  double zsum = 0.0, zbb = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (p.fixed[i]) continue;
    ++mobile;
    zsum += s.contacts_per_particle[i];
    if (s.rattler[i]) {
      ++s.rattlers;
    } else {
      ++backbone;
      zbb += count[i];
    }
  }
  s.coordination = mobile ? zsum / mobile : 0.0;
  s.coordination_backbone = backbone ? zbb / backbone : 0.0;

  // Static stress per lattice layer.
  const int layers = p.nz + 2;
  s.sigma_zz.assign(layers, 0.0);
  s.sigma_xz.assign(layers, 0.0);
  s.sigma_xx.assign(layers, 0.0);
  const double volume = p.box.lx * p.box.ly * p.layer_spacing;
  for (std::size_t c = 0; c < cl.size(); ++c) {
    if (!cl.touching[c]) continue;
    const auto [i, j] = cl.pairs[c];
    const Vec3 d = p.separation(i, j);
    const double r = d.norm();
    const Vec3 nrm = d / r;
    Vec3 fj = law.normal_response(p.radius[i] + p.radius[j] - r).force * nrm;
    if (law.tangential) fj += -law.k_t * cl.xi[c];
    // sum over both particles of 1/2 f r: (f^(j) r_ij) is the same seen from either end.
    for (auto k : {i, j}) {
      const int l = p.layer[k];
      if (l < 0 || l >= layers) continue;
      s.sigma_zz[l] += 0.5 * fj.z() * d.z() / volume;
      s.sigma_xz[l] += 0.5 * fj.x() * d.z() / volume;
      s.sigma_xx[l] += 0.5 * fj.x() * d.x() / volume;
    }
  }
  return s;
}

}  // namespace grainwave
