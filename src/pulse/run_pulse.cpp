#include "grainwave/pulse/run_pulse.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "grainwave/pulse/integrator.hpp"
#include "grainwave/pulse/stability.hpp"
#include "route.hpp"

namespace grainwave {

using namespace pulse_route;

namespace {

void validate(const PulseOptions& o, const ContactLaw& law, const Packing& packing) {
  law.validate();
  if (!(o.duration > 0.0)) bad("duration must be > 0 s, got " + num(o.duration));
  if (o.record && !(o.record_interval > 0.0)) bad("record_interval must be > 0 s, got " + num(o.record_interval));
  if (!(o.dt >= 0.0)) bad("dt must be >= 0 s (0 = default tc/dt_divisor), got " + num(o.dt));
  if (o.dt == 0.0 && !(o.dt_divisor > 0.0)) bad("dt_divisor must be > 0, got " + num(o.dt_divisor));
  if (!(o.stability_margin > 0.0 && o.stability_margin <= 1.0)) bad("stability_margin must be in (0, 1], got " + num(o.stability_margin));
  if (!(o.energy_tolerance > 0.0)) bad("energy_tolerance must be > 0");
  validate_source(o.source, packing);
}

// tc, the stability bound and dt (pulse/stability.hpp); refuses an unstable dt.
void choose_time_step(const Packing& packing, const ContactLaw& law, const PulseOptions& o, PulseResult& res) {
  ContactList cl(o.skin);
  cl.build(packing);
  res.tc = mean_contact_duration(packing, law, cl);
  res.omega_max_estimate = omega_max_estimate(packing, law, cl);
  res.dt_limit = o.stability_margin * 2.0 / res.omega_max_estimate;
  res.dt = o.dt > 0.0 ? o.dt : res.tc / o.dt_divisor;
  if (o.check_stability && !(res.dt < res.dt_limit))
    bad("time step dt = " + num(res.dt) + " s is beyond the stability limit: velocity Verlet needs dt < 2/w_max, "
        "with w_max <= " + num(res.omega_max_estimate) + " rad/s (Gershgorin bound) and margin " +
        num(o.stability_margin) + " the limit is dt < " + num(res.dt_limit) + " s; use a smaller dt");
  if (!o.unilateral && law.normal != NormalModel::linear)
    bad("bonded contacts (unilateral = false) need the linear normal law: the Hertz law has no continuation "
        "through zero overlap; use normal = linear or unilateral = true");
  if (!o.unilateral && o.reference_forces) bad("bonded contacts (unilateral = false) need reference_forces = false");
}

/// A tone burst must last at least two time steps, or it injects nothing.
void check_source_duration(const SourceOptions& src, double dt) {
  if (src.kind != SourceKind::velocity_pulse && !(src.cycles / src.frequency >= 2.0 * dt))
    bad("the tone burst lasts " + num(src.cycles / src.frequency) + " s (cycles / frequency), less than two time steps "
        "dt = " + num(dt) + " s, and would inject no energy; raise tone_cycles or lower tone_frequency_hz");
}

/// A run that completed is a result only if it stayed in the regime the tool
/// describes: energy was injected, and no particle left its lattice cell
/// (moved half a layer spacing), which a source far too strong does by
/// pushing particles through each other or through the fixed walls.
void check_physical(const Dem& dem, const Packing& packing, PulseResult& res) {
  if (!(res.injected_energy > 0.0) || !std::isfinite(res.injected_energy)) {
    res.completed = false;
    res.message = "the source injected no energy (" + num(res.injected_energy) +
                  " J); check the source velocity or the tone burst's amplitude and length";
    return;
  }
  double largest = 0.0;
  for (std::size_t i = 0; i < packing.size(); ++i)
    if (!packing.fixed[i]) largest = std::max(largest, dem.displacement(i).norm());
  if (!(largest < 0.5 * packing.layer_spacing)) {
    res.completed = false;
    res.message = "particles left their lattice cells: the largest displacement, " + num(largest) +
                  " m, exceeds half the layer spacing h = " + num(packing.layer_spacing) +
                  " m (the source is far too strong for lattice dynamics); lower velocity_m_s or tone_amplitude_m";
  }
}

}  // namespace

PulseResult run_pulse(const Packing& packing, const ContactLaw& law, const PulseOptions& o,
                      const ContactList* contacts) {
  validate(o, law, packing);
  PulseResult res;
  res.n_layers = packing.nz + 2;
  res.layer_spacing = packing.layer_spacing;
  res.record_interval = o.record ? o.record_interval : 0.0;
  res.particles = packing.size();
  choose_time_step(packing, law, o, res);
  check_source_duration(o.source, res.dt);

  Dem dem(packing, law, res.dt, o.skin, o.reference_forces, contacts);
  if (!o.unilateral) dem.bond_contacts();
  res.sigma_zz_static.assign(dem.sigma_zz().begin(), dem.sigma_zz().end());
  res.sigma_xz_static.assign(dem.sigma_xz().begin(), dem.sigma_xz().end());
  res.contacts_initial = dem.touching();
  install_source(dem, packing, o.source);

  EnergyMonitor monitor(law, o, res, dem.potential_energy() + dem.kinetic_energy(), dem.kinetic_energy());
  Recorder rec(dem, packing, res, monitor);
  if (o.record) rec.reserve(std::size_t(std::floor(o.duration / o.record_interval + 1e-9)) + 1);
  const auto start = std::chrono::steady_clock::now();
  const long n_steps = long(std::ceil(o.duration / res.dt - 1e-9));
  // progress: about every 2 % of the regular steps, then once at the end
  const ProgressReport progress{o, n_steps, std::max(1L, long(std::ceil(double(n_steps) / 50.0)))};
  const bool interpolate = o.record && o.sampling == Sampling::interpolate;
  const bool ok = interpolate ? run_interpolated(dem, rec, monitor, o, res, progress)
                              : run_split(dem, rec, monitor, o, res, progress);
  if (o.progress) o.progress(ok ? o.duration : std::min(dem.time(), o.duration), o.duration);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  res.completed = ok;
  if (ok) res.message = "completed";
  if (ok) check_physical(dem, packing, res);
  res.force_evaluations = dem.force_evaluations();
  res.rebuilds = dem.rebuilds();
  res.clapping_contacts = dem.clapping_contacts();
  res.contacts_final = interpolate ? res.contacts_initial + (rec.closed() - rec.opened())  // at the last sample
                                   : dem.touching();
  return res;
}

}  // namespace grainwave
