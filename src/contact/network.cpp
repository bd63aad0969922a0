#include "grainwave/contact/network.hpp"

#include <algorithm>

#include "grainwave/contact/geometry.hpp"

namespace grainwave {

void add_contact(ContactNetwork& net, const Pair& pair, double overlap, double normal_force, const Vec3& f_t,
                 const Vec3& branch) {
  net.pairs.push_back(pair);
  net.overlap.push_back(overlap);
  net.normal_force.push_back(normal_force);
  net.tangential_force.push_back(f_t);
  net.branch.push_back(branch);
}

ContactNetwork contact_network(const Packing& p, const ContactLaw& law, const ContactList& contacts) {
  ContactNetwork net;
  for_each_touching(p, contacts, [&](std::size_t c, std::uint32_t i, std::uint32_t j, const ContactGeometry& g) {
    const Vec3 ft = law.tangential && c < contacts.xi.size() ? Vec3(-law.k_t * contacts.xi[c]) : Vec3::Zero();
    add_contact(net, Pair{i, j}, g.delta, law.normal_response(g.delta).force, ft, g.d);
  });
  return net;
}

std::vector<std::array<double, 6>> particle_stress(const Packing& p, const ContactNetwork& net) {
  const std::size_t n = p.size();
  std::vector<std::array<double, 6>> s(n, std::array<double, 6>{});
  int top = 0;
  for (int l : p.layer) top = std::max(top, l);
  std::vector<double> per_layer(std::size_t(top) + 1, 0.0);
  for (int l : p.layer)
    if (l >= 0) per_layer[std::size_t(l)] += 1.0;
  const double layer_volume = p.box.lx * p.box.ly * p.layer_spacing;
  constexpr int a_of[6] = {0, 1, 2, 0, 0, 1}, b_of[6] = {0, 1, 2, 1, 2, 2};
  for (std::size_t c = 0; c < net.size(); ++c) {
    const Vec3 f = net.force_on_j(c), d = net.branch[c];
    for (std::uint32_t k : {net.pairs[c].i, net.pairs[c].j})
      for (int q = 0; q < 6; ++q) s[k][std::size_t(q)] += 0.5 * f[a_of[q]] * d[b_of[q]];
  }
  for (std::size_t i = 0; i < n; ++i) {
    const int l = p.layer[i];
    const double v = l >= 0 ? layer_volume / per_layer[std::size_t(l)] : 0.0;
    for (double& x : s[i]) x = v > 0.0 ? x / v : 0.0;
  }
  return s;
}

}  // namespace grainwave
