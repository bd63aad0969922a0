#include "grainwave/run/stages.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "grainwave/io/h5.hpp"
#include "grainwave/io/lammps.hpp"
#include "grainwave/io/packing_file.hpp"
#include "grainwave/util/progress.hpp"
#include "grainwave/version.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace grainwave {

void write_json_atomically(const fs::path& path, const json& j) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << j.dump(2) << "\n";
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
}

namespace {

json structure_summary(const Packing& p, const Structure& s) {
  json j;
  j["particles"] = p.size();
  j["mobile_particles"] = p.mobile_count();
  j["contacts"] = s.contacts;
  j["coordination"] = s.coordination;
  j["coordination_backbone"] = s.coordination_backbone;
  j["rattlers"] = s.rattlers;
  j["rattler_rule_min_contacts"] = s.min_contacts;
  j["mean_contact_force_N"] = s.mean_contact_force;
  j["max_force_N"] = s.max_force;
  j["relative_residual"] = s.mean_contact_force > 0 ? s.max_force / s.mean_contact_force : 0.0;
  j["sigma_zz0_Pa"] = std::vector<double>(s.sigma_zz.begin() + 1, s.sigma_zz.end() - 1);
  j["sigma_zz0_layers"] = "mobile layers 1..nz (static virial, layer volume lx ly h, compression > 0)";
  return j;
}

std::vector<json> intervals(const std::vector<double>& f, const std::vector<double>& k_mean, double f_max) {
  // Runs of frequencies (below f_max) where no coefficient passes the cut-off.
  std::vector<json> out;
  const double df = f.size() > 1 ? f[1] - f[0] : 0.0;
  std::size_t m = 1;
  while (m < f.size() && f[m] <= f_max) {
    if (std::isnan(k_mean[m])) {
      std::size_t e = m;
      while (e + 1 < f.size() && f[e + 1] <= f_max && std::isnan(k_mean[e + 1])) ++e;
      out.push_back({{"lo_khz", (f[m] - 0.5 * df) / 1e3}, {"hi_khz", (f[e] + 0.5 * df) / 1e3}});
      m = e + 1;
    } else {
      ++m;
    }
  }
  return out;
}

}  // namespace

PreparedPacking prepare_packing(const Case& c, std::uint64_t seed, const fs::path& dir, bool progress) {
  PreparedPacking r{make_packing(c, seed), ContactList(c.skin), {}, {}, false, {}};
  const fs::path file = dir / "packing.h5";
  const std::string params = packing_parameters(c, seed);
  if (fs::exists(file)) {
    try {
      SavedPacking saved = load_packing(file.string(), c.skin);
      if (saved.parameters == params) {
        r.packing = std::move(saved.packing);
        r.contacts = std::move(saved.contacts);
        r.reused = true;
      }
    } catch (const std::exception&) {
      // unreadable or foreign file: rebuild below
    }
  }
  if (!r.reused) {
    r.contacts.build(r.packing);
    RelaxOptions o = c.relax;
    o.progress = progress;
    r.relax = relax(r.packing, c.contact, r.contacts, o);
    if (!r.relax.converged)
      throw std::runtime_error("relaxation (" + r.relax.method + ") did not converge: max force " +
                               std::to_string(r.relax.max_force) + " N = " +
                               std::to_string(r.relax.relative_residual) + " of the mean contact force after " +
                               std::to_string(r.relax.steps) + " steps; raise [relax] max_steps or force_tolerance");
    fs::create_directories(dir);
    save_packing(file.string(), r.packing, r.contacts, params, seed);
    write_lammps_data((dir / "packing.data").string(), r.packing);
  }
  r.structure = analyse_structure(r.packing, c.contact, r.contacts);
  r.summary = structure_summary(r.packing, r.structure);
  r.summary["seed"] = seed;
  r.summary["reused_packing"] = r.reused;
  if (!r.reused)
    r.summary["relax"] = {{"method", r.relax.method}, {"steps", r.relax.steps},
                          {"force_evaluations", r.relax.force_evaluations}, {"energy_J", r.relax.energy},
                          {"wall_time_s", r.relax.seconds}};
  return r;
}

PulseResult read_pulse_h5(const std::string& path) {
  H5File f = H5File::open(path);
  PulseResult r;
  std::vector<std::size_t> shape;
  auto read = [&f](PulseResult::Samples& dst, const char* name, std::vector<std::size_t>* shp = nullptr) {
    const std::vector<double> v = f.read_doubles(name, shp);
    dst.assign(v.begin(), v.end());
  };
  read(r.sigma_zz, "sigma_zz", &shape);
  if (shape.size() != 2) throw std::runtime_error(path + ": sigma_zz must be [n_samples][n_layers]");
  r.n_samples = shape[0];
  r.n_layers = int(shape[1]);
  read(r.time, "time");
  read(r.sigma_xz, "sigma_xz");
  read(r.u_z, "u_z");
  read(r.u_x, "u_x");
  read(r.v_z, "v_z");
  read(r.v_x, "v_x");
  read(r.sigma_zz_static, "sigma_zz_static");
  read(r.sigma_xz_static, "sigma_xz_static");
  read(r.kinetic, "kinetic");
  read(r.potential, "potential");
  read(r.source_work, "source_work");
  r.opened = f.read_ints("opened");
  r.closed = f.read_ints("closed");
  r.dt = f.read_scalar("dt");
  r.tc = f.read_scalar("tc");
  r.dt_limit = f.read_scalar("dt_limit");
  r.omega_max_estimate = f.read_scalar("omega_max_estimate");
  r.record_interval = f.read_scalar("record_interval");
  r.layer_spacing = f.read_scalar("layer_spacing");
  r.injected_energy = f.read_scalar("injected_energy");
  r.max_energy_error = f.read_scalar("max_energy_error");
  r.clapping_contacts = std::int64_t(f.read_scalar("clapping_contacts"));
  r.contacts_initial = std::int64_t(f.read_scalar("contacts_initial"));
  r.contacts_final = std::int64_t(f.read_scalar("contacts_final"));
  r.steps = long(f.read_scalar("steps"));
  r.force_evaluations = long(f.read_scalar("force_evaluations"));
  r.completed = f.read_string_attribute("completed") == "true";
  r.message = f.read_string_attribute("message");
  return r;
}

json analyse_pulse(const Case& c, const PulseResult& r, const fs::path& dir) {
  const AnalysisConfig& a = c.analysis;
  if (r.n_samples < 4) throw std::runtime_error("pulse record too short to analyse (" + std::to_string(r.n_samples) + " samples)");
  const LayerSignal sig = layer_signal(r, a.quantity);
  TimeTransformOptions tt;
  tt.window = a.window;
  tt.baseline = a.baseline;
  const int layer = std::min(a.layer, r.n_layers - 2);
  const Spectrum spec = power_spectrum(sig, layer, tt);
  const FrequencyMap fmap = frequency_map(sig, tt);
  DispersionOptions dopt;
  dopt.time = tt;
  dopt.space = a.space;
  const DispersionMap dmap = dispersion_map(sig, dopt);
  MeanWavenumberOptions mo;
  mo.cutoff_factor = a.cutoff_factor;
  mo.mean_f_max = a.cutoff_f_max;
  const MeanWavenumber mk = mean_wavenumber(dmap, mo);
  const WaveSpeedFit speed = wave_speed(mk, a.speed_f_min, a.speed_f_max);
  const DispersionPoints ridge = dispersion_ridge(dmap, a.cutoff_factor);
  SineDispersionFit sine;
  if (ridge.k.size() >= 3) sine = fit_sine(ridge.k, ridge.omega, r.layer_spacing);
  const Transmission tr = transmission(fmap, 1);
  const double f_high = highest_frequency(spec.frequency, spec.amplitude);

  H5File f = H5File::create((dir / "analysis.h5").string());
  // The transforms are unnormalised sums (signal.hpp): their unit is the signal's.
  const std::string unit = a.quantity == Quantity::sigma_zz || a.quantity == Quantity::sigma_xz ? "Pa"
                         : a.quantity == Quantity::u_z || a.quantity == Quantity::u_x           ? "m"
                                                                                                : "m/s";
  f.write("spectrum/frequency", spec.frequency, {spec.frequency.size()}, "Hz");
  f.write("spectrum/amplitude", spec.amplitude, {spec.amplitude.size()}, unit);
  f.set_attribute("layer", double(layer), "/spectrum");
  f.write("frequency_map/frequency", fmap.frequency, {fmap.n_freq}, "Hz");
  f.write("frequency_map/amplitude", fmap.amplitude, {fmap.n_freq, std::size_t(fmap.n_layers)}, unit);
  f.write("dispersion/frequency", dmap.frequency, {dmap.n_freq}, "Hz");
  f.write("dispersion/wavenumber", dmap.wavenumber, {dmap.n_k}, "rad/m");
  f.write("dispersion/amplitude", dmap.amplitude, {dmap.n_freq, dmap.n_k}, unit);
  f.set_attribute("space_transform", to_string(dmap.space), "/dispersion");
  f.write("mean_wavenumber/frequency", mk.frequency, {mk.frequency.size()}, "Hz");
  f.write("mean_wavenumber/k_mean", mk.k_mean, {mk.k_mean.size()}, "rad/m");
  f.write_scalar("mean_wavenumber/cutoff", mk.cutoff, unit);
  f.write("ridge/k", ridge.k, {ridge.k.size()}, "rad/m");
  f.write("ridge/omega", ridge.omega, {ridge.omega.size()}, "rad/s");
  f.write("transmission/frequency", tr.frequency, {tr.n_freq}, "Hz");
  f.write("transmission/decay_per_layer", tr.decay_per_layer, {tr.n_freq}, "1/layer");
  f.set_attribute("quantity", to_string(a.quantity));
  f.set_attribute("window", to_string(a.window));
  f.set_attribute("baseline", to_string(a.baseline));
  f.set_attribute("grainwave_version", version);
  f.set_attribute("case", c.text);
  f.commit();

  json j;
  j["quantity"] = to_string(a.quantity);
  j["window"] = to_string(a.window);
  j["baseline"] = to_string(a.baseline);
  j["space_transform"] = to_string(dmap.space);
  j["dk_rad_m"] = dmap.dk;
  j["df_hz"] = dmap.df;
  j["spectrum_layer"] = layer;
  j["highest_frequency_hz"] = f_high;
  j["cutoff_factor"] = a.cutoff_factor;
  j["cutoff_f_max_hz"] = a.cutoff_f_max;
  j["wave_speed_m_s"] = speed.speed;
  j["wave_speed_range_hz"] = {a.speed_f_min, a.speed_f_max};
  j["wave_speed_points"] = speed.points;
  j["wave_speed_r2"] = speed.r2;
  j["sine_fit"] = {{"f0_hz", sine.omega0 / (2 * M_PI)}, {"h_m", sine.h}, {"speed_m_s", sine.speed()},
                   {"residual", sine.residual}, {"points", sine.points}, {"converged", sine.converged}};
  j["gaps"] = intervals(mk.frequency, mk.k_mean, a.cutoff_f_max > 0 ? a.cutoff_f_max : 1e300);
  return j;
}

json run_pulse_stage(const Case& c, const PreparedPacking& prep, const fs::path& dir, bool progress) {
  Progress line("pulse", progress);
  PulseOptions po = c.pulse;
  if (progress)
    po.progress = [&line](double t, double total) {
      char b[64];
      std::snprintf(b, sizeof b, "%.3g of %.3g ms simulated", 1e3 * t, 1e3 * total);
      line.update(t / total, b);
    };
  const PulseResult r = run_pulse(prep.packing, c.contact, po, &prep.contacts);
  write_pulse_h5((dir / "pulse.h5").string(), r,
                 {{"grainwave_version", version}, {"case", c.text}, {"case_path", c.path}});
  json j;
  j["completed"] = r.completed;
  j["message"] = r.message;
  j["dt_s"] = r.dt;
  j["tc_s"] = r.tc;
  j["dt_limit_s"] = r.dt_limit;
  j["steps"] = r.steps;
  j["samples"] = r.n_samples;
  j["wall_time_s"] = r.seconds;
  j["particle_steps_per_s"] = r.seconds > 0 ? double(r.particles) * r.steps / r.seconds : 0.0;
  j["max_energy_error"] = r.max_energy_error;
  j["clapping_contacts"] = r.clapping_contacts;
  j["contacts_initial"] = r.contacts_initial;
  j["contacts_final"] = r.contacts_final;
  if (!r.completed)
    throw std::runtime_error("pulse run stopped: " + r.message + " (recorded so far: " + (dir / "pulse.h5").string() +
                             "); lower [pulse] dt_s or raise dt_divisor");
  j["analysis"] = analyse_pulse(c, r, dir);
  return j;
}

}  // namespace grainwave

namespace grainwave {

PulseResult average_pulses(const std::vector<PulseResult>& runs) {
  if (runs.empty()) throw std::invalid_argument("average_pulses: no runs");
  PulseResult a = runs.front();
  for (std::size_t i = 1; i < runs.size(); ++i) {
    const PulseResult& r = runs[i];
    if (r.n_samples != a.n_samples || r.n_layers != a.n_layers || r.record_interval != a.record_interval)
      throw std::runtime_error("average_pulses: realisation " + std::to_string(i + 1) + " has " +
                               std::to_string(r.n_samples) + " samples of " + std::to_string(r.n_layers) +
                               " layers, the first " + std::to_string(a.n_samples) + " of " +
                               std::to_string(a.n_layers) + ": an ensemble needs the same duration and lattice");
    auto add = [](PulseResult::Samples& acc, const PulseResult::Samples& v) {
      for (std::size_t k = 0; k < acc.size(); ++k) acc[k] += v[k];
    };
    for (auto m : {&PulseResult::sigma_zz, &PulseResult::sigma_xz, &PulseResult::u_z, &PulseResult::u_x,
                   &PulseResult::v_z, &PulseResult::v_x, &PulseResult::sigma_zz_static, &PulseResult::sigma_xz_static,
                   &PulseResult::kinetic, &PulseResult::potential, &PulseResult::source_work})
      add(a.*m, r.*m);
    for (std::size_t k = 0; k < a.opened.size(); ++k) {
      a.opened[k] += r.opened[k];
      a.closed[k] += r.closed[k];
    }
    a.clapping_contacts += r.clapping_contacts;
    a.contacts_initial += r.contacts_initial;
    a.contacts_final += r.contacts_final;
    a.steps += r.steps;
    a.force_evaluations += r.force_evaluations;
    a.seconds += r.seconds;
    a.injected_energy += r.injected_energy;
    a.max_energy_error = std::max(a.max_energy_error, r.max_energy_error);
    a.completed = a.completed && r.completed;
  }
  const double inv = 1.0 / double(runs.size());
  for (auto m : {&PulseResult::sigma_zz, &PulseResult::sigma_xz, &PulseResult::u_z, &PulseResult::u_x,
                 &PulseResult::v_z, &PulseResult::v_x, &PulseResult::sigma_zz_static, &PulseResult::sigma_xz_static,
                 &PulseResult::kinetic, &PulseResult::potential, &PulseResult::source_work})
    for (double& x : a.*m) x *= inv;
  a.injected_energy *= inv;
  a.message = "coherent average of " + std::to_string(runs.size()) + " realisations (counts summed)";
  return a;
}

}  // namespace grainwave
