// The integrator on compute_forces itself (Dem(..., reference_forces = true)),
// and dem_forces, which exposes the specialised loops for a comparison with
// compute_forces.
#include <algorithm>

#include "../state.hpp"
#include "grainwave/contact/virial.hpp"

namespace grainwave {

void Dem::Impl::reference_kernel(double tau, bool record) {
  sync_packing();
  cl.touching.assign(pi.size(), 0);
  std::vector<Vec3> v(n), w(n);
  for (std::size_t i = 0; i < n; ++i) {
    v[i] = Vec3(vx[i], vy[i], vz[i]);
    w[i] = Vec3(wx[i], wy[i], wz[i]);
  }
  const SpringRates rates{v, w, tau};
  ForceField ff;
  compute_forces(p, law, cl, ff, &rates);
  for (std::size_t i = 0; i < n; ++i) {
    fx[i] = ff.force[i].x(); fy[i] = ff.force[i].y(); fz[i] = ff.force[i].z();
    tx[i] = ff.torque[i].x(); ty[i] = ff.torque[i].y(); tz[i] = ff.torque[i].z();
  }
  for (std::size_t c = 0; c < pi.size(); ++c) {
    const std::uint8_t now = cl.touching[c], before = touch[c];
    opened += before & (now ^ 1);
    closed += now & (before ^ 1);
    ever[c] |= before ^ now;
    touch[c] = now;
    xix[c] = cl.xi[c].x(); xiy[c] = cl.xi[c].y(); xiz[c] = cl.xi[c].z();
  }
  if (record) {
    energy = ff.energy;
    normal_force_sum = ff.normal_force_sum;
    contacts = std::int64_t(ff.contacts);
    sliding = std::int64_t(ff.sliding);
    // The layer stress as analyse_structure computes it.
    LayerVirial s = layer_virial(p, law, cl);
    szz = std::move(s.zz);
    sxz = std::move(s.xz);
  }
}

void dem_forces(const Packing& p, const ContactLaw& law, ContactList& contacts, ForceField& out,
                const SpringRates* rates) {
  // Integrator state set up from the packing and list as given (no rebuild).
  Dem::Impl s(p, law, contacts);
  s.init_particles(rates);
  s.load_pairs();
  s.touch.assign(s.pi.size(), 0);
  s.ever.assign(s.pi.size(), 0);
  s.want_totals = true;
  s.evaluate(rates ? rates->dt : 0.0, true);
  const std::size_t n = s.n;
  out.force.assign(n, Vec3::Zero());
  out.torque.assign(n, Vec3::Zero());
  for (std::size_t i = 0; i < n; ++i) {
    out.force[i] = Vec3(s.fx[i], s.fy[i], s.fz[i]);
    out.torque[i] = Vec3(s.tx[i], s.ty[i], s.tz[i]);
  }
  out.energy = s.energy;
  out.contacts = std::size_t(s.contacts);
  out.sliding = std::size_t(s.sliding);
  out.normal_force_sum = s.normal_force_sum;
  contacts.touching = s.touch;
  contacts.xi.resize(s.pi.size());
  for (std::size_t c = 0; c < s.pi.size(); ++c) contacts.xi[c] = Vec3(s.xix[c], s.xiy[c], s.xiz[c]);
}

}  // namespace grainwave
