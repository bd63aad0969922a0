#include "grainwave/contact/virial.hpp"

#include "grainwave/contact/geometry.hpp"

namespace grainwave {

LayerVirial layer_virial(const Packing& p, const ContactLaw& law, const ContactList& cl) {
  const std::size_t layers = std::size_t(p.nz + 2);
  LayerVirial s{std::vector<double>(layers, 0.0), std::vector<double>(layers, 0.0)};
  const double volume = p.box.lx * p.box.ly * p.layer_spacing;
  for (std::size_t c = 0; c < cl.size(); ++c) {
    if (!cl.touching[c]) continue;
    const auto [i, j] = cl.pairs[c];
    const ContactGeometry g = contact_geometry(p, i, j);
    Vec3 fj = law.normal_response(g.delta).force * g.n;
    if (law.tangential) fj += -law.k_t * cl.xi[c];
    add_contact_virial(p, i, j, g.d, fj, volume, s);
  }
  return s;
}

}  // namespace grainwave
