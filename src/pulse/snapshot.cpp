// Snapshots of the integrator's state (pulse/snapshot.hpp): read from the
// arrays of Dem::Impl between two steps, never inside the force loops.
#include "grainwave/pulse/snapshot.hpp"

#include "grainwave/contact/geometry.hpp"
#include "state.hpp"

namespace grainwave {

ContactNetwork Dem::contact_network() const {
  Impl& s = *impl_;
  s.sync_packing();  // p.u from the particle arrays (what a rebuild does too; no effect on the run)
  ContactNetwork net;
  for (std::size_t c = 0; c < s.pi.size(); ++c) {
    const ContactGeometry g = contact_geometry(s.p, s.pi[c], s.pj[c]);
    // bonded: the frozen pairs only, at any overlap; unilateral: the overlapping pairs
    const bool bonded = s.bonded;
    if (bonded ? s.bond[c] == 0.0 : !(g.delta > 0.0)) continue;
    const double fn = bonded ? s.law.normal_response_bonded(g.delta).force : s.law.normal_response(g.delta).force;
    const Vec3 ft = s.law.tangential ? Vec3(-s.law.k_t * Vec3(s.xix[c], s.xiy[c], s.xiz[c])) : Vec3::Zero();
    add_contact(net, Pair{s.pi[c], s.pj[c]}, g.delta, fn, ft, g.d);
  }
  return net;
}

Snapshot take_snapshot(const Dem& dem, long index) {
  Snapshot snap;
  snap.index = index;
  snap.time = dem.time();
  snap.contacts = dem.contact_network();
  snap.packing = dem.packing();
  const std::size_t n = dem.size();
  snap.velocity.resize(n);
  snap.angular_velocity.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    snap.velocity[i] = dem.velocity(i);
    snap.angular_velocity[i] = dem.angular_velocity(i);
  }
  snap.stress = particle_stress(snap.packing, snap.contacts);
  return snap;
}

}  // namespace grainwave
