// The contact network and the per-particle stress: forces tie to
// compute_forces particle by particle, and the per-particle stress averages
// to the layer stress of layer_virial in every layer.
#include <catch2/catch.hpp>

#include <cmath>

#include "grainwave/contact/network.hpp"
#include "grainwave/contact/virial.hpp"
#include "support/fixtures.hpp"

using namespace grainwave;

namespace {

/// A 4 x 4 x 3 crystal with displaced particles and, when frictional, springs on every pair.
Packing disturbed(ContactList& cl, const ContactLaw& law) {
  FccSpec spec;
  spec.nz = 3;
  Packing p = make_fcc(spec);
  Random rng(5);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i]) p.u[i] = Vec3(rng.uniform(-3e-7, 3e-7), rng.uniform(-3e-7, 3e-7), rng.uniform(-3e-7, 3e-7));
  cl = ContactList(5e-5);
  cl.build(p);
  if (law.tangential)
    for (auto& x : cl.xi) x = Vec3(rng.uniform(-1e-7, 1e-7), rng.uniform(-1e-7, 1e-7), rng.uniform(-1e-7, 1e-7));
  return p;
}

}  // namespace

TEST_CASE("contact network: forces sum to compute_forces, particle stress averages to the layer stress",
          "[unit][contact]") {
  for (const ContactLaw& law : {ContactLaw{}, test::frictional(), test::hertz()}) {
    ContactList cl;
    const Packing p = disturbed(cl, law);
    // springs within the Coulomb cap, as compute_forces leaves them without rates
    ForceField ff;
    compute_forces(p, law, cl, ff);
    const ContactNetwork net = contact_network(p, law, cl);
    CHECK(net.size() == ff.contacts);
    std::vector<Vec3> f(p.size(), Vec3::Zero());
    double fn_sum = 0.0;
    for (std::size_t c = 0; c < net.size(); ++c) {
      CHECK(net.overlap[c] > 0.0);
      CHECK(net.normal_force[c] == law.normal_response(net.overlap[c]).force);
      CHECK(net.branch[c] == p.separation(net.pairs[c].i, net.pairs[c].j));
      f[net.pairs[c].j] += net.force_on_j(c);
      f[net.pairs[c].i] -= net.force_on_j(c);
      fn_sum += net.normal_force[c];
    }
    CHECK(std::abs(fn_sum - ff.normal_force_sum) <= 1e-12 * ff.normal_force_sum);
    double scale = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) scale = std::max(scale, ff.force[i].norm());
    for (std::size_t i = 0; i < p.size(); ++i) CHECK((f[i] - ff.force[i]).norm() <= 1e-12 * scale);

    const auto s = particle_stress(p, net);
    const LayerVirial lv = layer_virial(p, law, cl);
    for (int l = 0; l < p.nz + 2; ++l) {
      double zz = 0.0, xz = 0.0, count = 0.0;
      for (std::size_t i = 0; i < p.size(); ++i)
        if (p.layer[i] == l) zz += s[i][2], xz += s[i][4], count += 1.0;
      CHECK(std::abs(zz / count - lv.zz[l]) <= 1e-12 * std::abs(lv.zz[l]));
      CHECK(std::abs(xz / count - lv.xz[l]) <= 1e-12 * std::abs(lv.zz[l]));
    }
  }
}
