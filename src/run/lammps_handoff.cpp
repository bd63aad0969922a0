// The pulse handed to LAMMPS and taken back (run/lammps_handoff.hpp,
// docs/lammps.md).
#include "grainwave/run/lammps_handoff.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "grainwave/contact/list.hpp"
#include "grainwave/io/atomic_file.hpp"
#include "grainwave/io/lammps.hpp"
#include "grainwave/io/lammps_output.hpp"
#include "grainwave/io/pulse_file.hpp"
#include "grainwave/pulse/stability.hpp"
#include "grainwave/pulse/stencil.hpp"
#include "grainwave/run/realisation.hpp"
#include "grainwave/run/stages.hpp"
#include "grainwave/util/errors.hpp"
#include "grainwave/version.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace grainwave {

namespace {

constexpr const char* handoff_format = "grainwave lammps handoff 1";

[[noreturn]] void refuse(const Case& c, const std::string& key, const std::string& why) {
  throw CaseError(c.path + ": " + key + ": LAMMPS cannot take this pulse: " + why +
                  " (docs/lammps.md lists what the handoff reproduces)");
}

/// Regular steps the pulse route takes (src/pulse/sampler.cpp run_interpolated):
/// ceil(T / dt), or up to the last frame a sample's stencil needs.
long steps_of(double duration, double interval, double dt) {
  long steps = long(std::ceil(duration / dt - 1e-9));
  const long n_samples = long(std::floor(duration / interval + 1e-9));
  for (long s = 0; s <= n_samples; ++s) steps = std::max(steps, sample_stencil(s, interval, dt).last);
  return steps;
}

/// Mean of a component of the relaxed displacements over each layer [m].
std::vector<double> layer_mean(const Packing& p, int component, int n_layers) {
  std::vector<double> sum(std::size_t(n_layers), 0.0), count(std::size_t(n_layers), 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    sum[std::size_t(p.layer[i])] += p.u[i][component];
    count[std::size_t(p.layer[i])] += 1.0;
  }
  for (std::size_t l = 0; l < sum.size(); ++l) sum[l] = count[l] > 0 ? sum[l] / count[l] : 0.0;
  return sum;
}

}  // namespace

void check_lammps_handoff(const Case& c) {
  if (c.packing.seeds.size() != 1)
    refuse(c, "[packing] seeds", "the deck runs one realisation; give a single seed and export each seed apart");
  if (c.contact.tangential)
    refuse(c, "[contact] tangential = true",
           "the relaxed packing's tangential springs hold it in equilibrium and a LAMMPS data file carries no contact "
           "history (LAMMPS would start them at zero); gran/*/history projects the spring onto the tangent plane "
           "after the increment without keeping its length, grainwave turns it keeping its length first "
           "(docs/theory.md section 2); and compute stress/atom gives r_x f_z where grainwave's sigma_xz is f_x r_z, "
           "equal only for central forces; use tangential = false");
  if (c.pulse.source.kind != SourceKind::velocity_pulse)
    refuse(c, "[pulse] source = \"tone\"", "the deck reproduces the velocity pulse only; use source = \"pulse\"");
  if (!c.pulse.unilateral)
    refuse(c, "[pulse] contacts = \"bonded\"",
           "LAMMPS's granular pair styles have no contact that continues through zero overlap; use \"unilateral\"");
  if (c.pulse.sampling != Sampling::interpolate)
    refuse(c, "[pulse] sampling = \"split\"",
           "LAMMPS runs the regular grid only (the import interpolates as sampling = \"interpolate\"); use it");
  if (!c.pulse.record) refuse(c, "[pulse]", "a pulse without a record has nothing to hand back");
  if (c.contact.normal == NormalModel::hertz) {
    // gran/hertz/history: f = Kn sqrt(R_eff delta) delta with R_eff per pair;
    // grainwave's k_H is one constant, so only equal radii give one Kn.
    const Packing p = make_packing(c, c.packing.seeds.front());
    for (double a : p.radius)
      if (a != p.radius.front())
        refuse(c, "[contact] model = \"hertz\"",
               "gran/hertz/history scales the force by sqrt(R_eff) of each pair, a_i a_j / (a_i + a_j), and "
               "grainwave's k_H is one constant: the laws agree only when every radius is the same; use equal radii "
               "(radius_spread 0) or model = \"linear\"");
  }
}

LammpsExport export_lammps(const Case& c, const fs::path& dir, bool progress) {
  check_lammps_handoff(c);
  prepare_output(dir);
  const PreparedPacking prep = prepare_packing(c, c.packing.seeds.front(), dir, progress);
  const Packing& p = prep.packing;
  const PulseOptions& o = c.pulse;
  // dt as run_pulse chooses it (src/pulse/run_pulse.cpp choose_time_step)
  ContactList cl(o.skin);
  cl.build(p);
  const double tc = mean_contact_duration(p, c.contact, cl);
  const double w_max = omega_max_estimate(p, c.contact, cl);
  const double dt_limit = o.stability_margin * 2.0 / w_max;
  const double dt = o.dt > 0.0 ? o.dt : tc / o.dt_divisor;
  if (o.check_stability && !(dt < dt_limit))
    throw CaseError(c.path + ": [pulse] time step dt = " + std::to_string(dt) +
                    " s is beyond the stability limit dt < " + std::to_string(dt_limit) + " s; use a smaller dt");

  LammpsExport e;
  LammpsDeck& d = e.deck;
  d.pair = c.contact.normal == NormalModel::linear ? LammpsPairStyle::hooke : LammpsPairStyle::hertz;
  d.kn = c.contact.normal == NormalModel::linear ? c.contact.k : c.contact.k_hertz / std::sqrt(0.5 * p.radius.front());
  d.dt = dt;
  d.steps = steps_of(o.duration, o.record_interval, dt);
  d.skin = o.skin;
  d.n_layers = p.nz + 2;
  d.layer_spacing = p.layer_spacing;
  double z0 = 0.0, n0 = 0.0;
  std::vector<double> count(std::size_t(d.n_layers), 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    count[std::size_t(p.layer[i])] += 1.0;
    if (p.layer[i] == 0) z0 += p.position(i).z(), n0 += 1.0;
  }
  d.z_layer0 = z0 / n0;
  d.source_layer = o.source.layer;
  const Vec3 v = o.source.velocity * direction(o.source.polarisation);
  d.vx = v.x();
  d.vz = v.z();
  d.thermo_every = std::max(1L, d.steps / 20);
  e.frames = d.steps + 1;
  e.particles = p.size();
  e.reused = prep.reused;

  json j;
  j["format"] = handoff_format;
  j["grainwave_version"] = version;
  j["case"] = c.text;
  j["case_path"] = c.path;
  j["n_layers"] = d.n_layers;
  j["layer_counts"] = count;
  j["u0_z_m"] = layer_mean(p, 2, d.n_layers);
  j["u0_x_m"] = layer_mean(p, 0, d.n_layers);
  j["box_lx_m"] = p.box.lx;
  j["box_ly_m"] = p.box.ly;
  j["layer_spacing_m"] = p.layer_spacing;
  j["dt_s"] = dt;
  j["tc_s"] = tc;
  j["dt_limit_s"] = dt_limit;
  j["omega_max_estimate_rad_s"] = w_max;
  j["duration_s"] = o.duration;
  j["record_interval_s"] = o.record_interval;
  j["steps"] = d.steps;
  j["particles"] = p.size();
  write_json_atomically(dir / lammps_handoff_file, j);
  // packing.data of the very packing the deck runs (also when packing.h5 was reused)
  write_lammps_data((dir / lammps_data_file).string(), p);
  write_lammps_deck((dir / lammps_deck_file).string(), d);
  // an earlier deck's LAMMPS output is not this deck's: import-lammps must not find it
  for (const char* stale : {lammps_layers_file, lammps_energy_file}) fs::remove(dir / stale);
  return e;
}

namespace {

/// handoff.json, checked: every field the import needs, of the right type and range.
struct Handoff {
  json j;
  std::string path;
  int n_layers = 0;
  std::vector<double> counts, u0_z, u0_x;
  double lx = 0, ly = 0, h = 0, dt = 0, tc = 0, dt_limit = 0, w_max = 0, duration = 0, interval = 0;
  long steps = 0;
  std::size_t particles = 0;

  [[noreturn]] void bad(const std::string& what) const {
    throw InputError("LAMMPS handoff " + path + ": " + what + " (write it again with grainwave export-lammps)");
  }
  double positive(const char* key) const {
    if (!j.contains(key) || !j[key].is_number()) bad(std::string("'") + key + "' is missing or not a number");
    const double v = j[key].get<double>();
    if (!(std::isfinite(v) && v > 0)) bad(std::string("'") + key + "' must be finite and > 0");
    return v;
  }
  std::vector<double> array(const char* key) const {
    if (!j.contains(key) || !j[key].is_array() || j[key].size() != std::size_t(n_layers))
      bad(std::string("'") + key + "' must be an array of " + std::to_string(n_layers) + " numbers");
    std::vector<double> v;
    for (const auto& x : j[key]) {
      if (!x.is_number() || !std::isfinite(x.get<double>())) bad(std::string("'") + key + "' holds a value that is not a finite number");
      v.push_back(x.get<double>());
    }
    return v;
  }
  std::string text(const char* key) const {
    if (!j.contains(key) || !j[key].is_string()) bad(std::string("'") + key + "' is missing or not a string");
    return j[key].get<std::string>();
  }
};

Handoff read_handoff(const fs::path& dir) {
  Handoff hd;
  hd.path = (dir / lammps_handoff_file).string();
  std::error_code ec;
  if (!fs::is_regular_file(hd.path, ec))
    throw InputError("LAMMPS handoff " + hd.path + ": not found (DIR must be a directory written by grainwave "
                     "export-lammps)");
  std::ifstream in(hd.path);
  hd.j = json::parse(in, nullptr, false);
  if (hd.j.is_discarded() || !hd.j.is_object()) hd.bad("not a JSON object");
  if (hd.text("format") != handoff_format) hd.bad("format is not '" + std::string(handoff_format) + "'");
  const double nl = hd.positive("n_layers"), steps = hd.positive("steps"), np = hd.positive("particles");
  if (!(nl >= 3 && nl <= double(1 << 24) && nl == std::floor(nl))) hd.bad("'n_layers' must be a whole number >= 3");
  if (!(steps <= 2e9 && steps == std::floor(steps))) hd.bad("'steps' must be a whole number in [1, 2e9]");
  if (!(np <= 1e12 && np == std::floor(np))) hd.bad("'particles' must be a whole number");
  hd.n_layers = int(nl);
  hd.steps = long(steps);
  hd.particles = std::size_t(np);
  hd.counts = hd.array("layer_counts");
  for (double x : hd.counts)
    if (!(x >= 1 && x == std::floor(x))) hd.bad("'layer_counts' must hold whole numbers >= 1");
  hd.u0_z = hd.array("u0_z_m");
  hd.u0_x = hd.array("u0_x_m");
  hd.lx = hd.positive("box_lx_m");
  hd.ly = hd.positive("box_ly_m");
  hd.h = hd.positive("layer_spacing_m");
  hd.dt = hd.positive("dt_s");
  hd.tc = hd.positive("tc_s");
  hd.dt_limit = hd.positive("dt_limit_s");
  hd.w_max = hd.positive("omega_max_estimate_rad_s");
  hd.duration = hd.positive("duration_s");
  hd.interval = hd.positive("record_interval_s");
  if (!(hd.interval <= hd.duration)) hd.bad("'record_interval_s' exceeds 'duration_s'");
  if (steps_of(hd.duration, hd.interval, hd.dt) != hd.steps) hd.bad("'steps' does not match dt, duration and record interval");
  hd.text("case");
  hd.text("case_path");
  return hd;
}

/// Every frame's layer counts are the packing's (the chunks are its layers).
void check_counts(const LammpsLayerFrames& f, const Handoff& hd, const std::string& path) {
  for (std::size_t k = 0; k < f.step.size(); ++k)
    for (int l = 0; l < hd.n_layers; ++l)
      if (f.at(k, l, 0) != hd.counts[std::size_t(l)])
        throw InputError("LAMMPS output " + path + ":" + std::to_string(f.line[k] + 1 + l) + ": layer " +
                         std::to_string(l) + " counts " + std::to_string(std::llround(f.at(k, l, 0))) + " particles at step " +
                         std::to_string(f.step[k]) + "; the packing has " + std::to_string(std::llround(hd.counts[std::size_t(l)])) +
                         " (a particle left its layer, or the output is another packing's)");
}

/// The record: the samples of Sampling::interpolate from the LAMMPS frames.
PulseResult to_record(const Handoff& hd, const LammpsLayerFrames& f, const LammpsEnergyFrames& e) {
  PulseResult r;
  const int L = hd.n_layers;
  r.n_layers = L;
  r.record_interval = hd.interval;
  r.layer_spacing = hd.h;
  r.dt = hd.dt;
  r.tc = hd.tc;
  r.dt_limit = hd.dt_limit;
  r.omega_max_estimate = hd.w_max;
  r.steps = hd.steps;
  r.force_evaluations = hd.steps;
  r.particles = hd.particles;
  const double area_h = hd.lx * hd.ly * hd.h;  // the layer's volume: LAMMPS's stress/atom is -(virial) [Pa m^3]
  for (int l = 0; l < L; ++l) {
    r.sigma_zz_static.push_back(-f.at(0, l, 1) / area_h);
    r.sigma_xz_static.push_back(-f.at(0, l, 2) / area_h);
  }
  auto touching = [&e](long k) { return std::int64_t(std::llround(0.5 * e.contacts2[std::size_t(k)])); };
  r.contacts_initial = touching(0);
  std::int64_t previous = r.contacts_initial, widest = 0;
  for (std::size_t k = 0; k < e.step.size(); ++k)
    widest = std::max<std::int64_t>(widest, std::llabs(touching(long(k)) - r.contacts_initial));
  r.clapping_contacts = widest;
  const long n_samples = long(std::floor(hd.duration / hd.interval + 1e-9));
  std::vector<double> row(6 * std::size_t(L));
  for (long s = 0; s <= n_samples; ++s) {
    const SampleStencil st = sample_stencil(s, hd.interval, hd.dt);
    std::fill(row.begin(), row.end(), 0.0);
    double ke = 0.0;
    for (int q = 0; q < st.points(); ++q) {
      const std::size_t k = std::size_t(st.k0 + q);
      for (int l = 0; l < L; ++l)
        for (int c = 0; c < 6; ++c) row[std::size_t(c) * L + l] += st.w[q] * f.at(k, l, 1 + c);
      ke += st.w[q] * (e.translation[k] + e.rotation[k]);
    }
    r.time.push_back(double(s) * hd.interval);
    for (int l = 0; l < L; ++l) {
      const double n = hd.counts[std::size_t(l)];
      r.sigma_zz.push_back(-row[0 * L + l] / area_h);
      r.sigma_xz.push_back(-row[1 * L + l] / area_h);
      r.u_z.push_back(hd.u0_z[std::size_t(l)] + row[2 * L + l] / n);
      r.u_x.push_back(hd.u0_x[std::size_t(l)] + row[3 * L + l] / n);
      r.v_z.push_back(row[4 * L + l] / n);
      r.v_x.push_back(row[5 * L + l] / n);
    }
    r.kinetic.push_back(ke);
    // gran/* pair styles tally no energy: the contacts' elastic energy is not in LAMMPS's output
    r.potential.push_back(std::numeric_limits<double>::quiet_NaN());
    r.source_work.push_back(0.0);  // the velocity pulse: no driven wall
    const std::int64_t now = touching(st.floor), change = now - previous;
    r.closed.push_back(std::max<std::int64_t>(change, 0));
    r.opened.push_back(std::max<std::int64_t>(-change, 0));
    previous = now;
    ++r.n_samples;
  }
  r.contacts_final = previous;
  r.injected_energy = e.translation[0] + e.rotation[0];
  r.max_energy_error = std::numeric_limits<double>::quiet_NaN();
  r.completed = true;
  r.message = "completed";
  return r;
}

}  // namespace

PulseResult import_lammps(const fs::path& dir) {
  const Handoff hd = read_handoff(dir);
  const long frames = hd.steps + 1;
  const std::string layers = (dir / lammps_layers_file).string(), energy = (dir / lammps_energy_file).string();
  const LammpsLayerFrames f = read_lammps_layers(layers, hd.n_layers, frames);
  check_counts(f, hd, layers);
  const LammpsEnergyFrames e = read_lammps_energy(energy, frames);
  const PulseResult r = to_record(hd, f, e);
  remove_stale_temporaries(dir);
  write_pulse_h5((dir / "pulse.h5").string(), r,
                 {{"grainwave_version", version},
                  {"case", hd.j["case"].get<std::string>()},
                  {"case_path", hd.j["case_path"].get<std::string>()},
                  {"source", "lammps"},
                  {"lammps_potential", "not recorded: LAMMPS's gran/* pair styles tally no energy (potential and "
                                       "max_energy_error are NaN)"},
                  {"lammps_contact_counts", "opened and closed are the net changes of the touching pairs per sample "
                                            "(LAMMPS compute contact/atom), clapping_contacts the largest net change: "
                                            "lower bounds of grainwave's counts"}});
  return r;
}

}  // namespace grainwave
