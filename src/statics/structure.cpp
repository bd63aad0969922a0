#include "grainwave/statics/structure.hpp"

#include "grainwave/contact/virial.hpp"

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
  LayerVirial v = layer_virial(p, law, cl);
  s.sigma_zz = std::move(v.zz);
  s.sigma_xz = std::move(v.xz);
  return s;
}

}  // namespace grainwave
