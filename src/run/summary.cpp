#include "grainwave/run/summary.hpp"

#include <algorithm>
#include <cmath>

#include "grainwave/fit/sine.hpp"
#include "grainwave/fit/velocity.hpp"
#include "grainwave/util/memory.hpp"

using json = nlohmann::json;

namespace grainwave {

SineFitSummary to_summary(const fit::SineDispersionFit& f) {
  return {f.omega0 / (2 * M_PI), f.h, f.speed(), f.residual, f.points, f.converged, f.k_min, f.k_max};
}

VelocitySummary to_summary(const fit::RidgeVelocity& v, double f_lo, double f_hi) {
  const fit::MeanGroupVelocity m = fit::mean_group_velocity(v, f_lo, f_hi);
  return {int(v.k.size()), v.half_width, {f_lo, f_hi}, m.value, m.points};
}

namespace {

json to_json(const SineFitSummary& f) {
  return {{"f0_hz", f.f0_hz},       {"h_m", f.h_m},           {"speed_m_s", f.speed_m_s},
          {"residual", f.residual}, {"points", f.points},     {"converged", f.converged},
          {"k_min_rad_m", f.k_min_rad_m}, {"k_max_rad_m", f.k_max_rad_m}};
}

json to_json(const VelocitySummary& v) {
  return {{"ridge_points", v.ridge_points},
          {"half_width", v.half_width},
          {"range_hz", {v.range_hz[0], v.range_hz[1]}},
          {"mean_group_velocity_m_s",
           std::isfinite(v.mean_group_velocity_m_s) ? json(v.mean_group_velocity_m_s) : json(nullptr)},
          {"mean_points", v.mean_points}};
}

}  // namespace

json to_json(const fit::Interval& g) { return {{"lo_khz", fit::khz(g.lo_hz)}, {"hi_khz", fit::khz(g.hi_hz)}}; }

json to_json(const std::vector<fit::Interval>& gaps) {
  json j = json::array();
  for (const fit::Interval& g : gaps) j.push_back(to_json(g));
  return j;
}

json to_json(const RunHeader& h) {
  return {{"grainwave_version", h.grainwave_version},
          {"command", h.command},
          {"case", h.case_path},
          {"name", h.name},
          {"malloc_huge_pages", malloc_huge_pages()}};
}

json to_json(const PackingSummary& s) {
  json j;
  j["particles"] = s.particles;
  j["mobile_particles"] = s.mobile_particles;
  j["contacts"] = s.contacts;
  j["coordination"] = s.coordination;
  j["coordination_backbone"] = s.coordination_backbone;
  j["rattlers"] = s.rattlers;
  j["rattler_rule_min_contacts"] = s.rattler_rule_min_contacts;
  j["mean_contact_force_N"] = s.mean_contact_force_N;
  j["max_force_N"] = s.max_force_N;
  j["relative_residual"] = s.relative_residual;
  j["sigma_zz0_Pa"] = s.sigma_zz0_Pa;
  j["sigma_zz0_layers"] = "mobile layers 1..nz (static virial, layer volume lx ly h, compression > 0)";
  j["seed"] = s.seed;
  j["reused_packing"] = s.reused_packing;
  if (s.relax)
    j["relax"] = {{"method", s.relax->method}, {"steps", s.relax->steps},
                  {"force_evaluations", s.relax->force_evaluations}, {"energy_J", s.relax->energy_J},
                  {"wall_time_s", s.relax->wall_time_s}};
  if (!s.directory.empty()) j["directory"] = s.directory;
  return j;
}

json to_json(const PulseAnalysisSummary& s) {
  json j;
  j["quantity"] = s.quantity;
  j["window"] = s.window;
  j["baseline"] = s.baseline;
  j["space_transform"] = s.space_transform;
  j["dk_rad_m"] = s.dk_rad_m;
  j["df_hz"] = s.df_hz;
  j["spectrum_layer"] = s.spectrum_layer;
  j["highest_frequency_hz"] = s.highest_frequency_hz;
  j["cutoff_factor"] = s.cutoff_factor;
  j["cutoff_f_max_hz"] = s.cutoff_f_max_hz;
  j["wave_speed_m_s"] = s.wave_speed_m_s;
  j["wave_speed_range_hz"] = {s.wave_speed_range_hz[0], s.wave_speed_range_hz[1]};
  j["wave_speed_points"] = s.wave_speed_points;
  j["wave_speed_r2"] = s.wave_speed_r2;
  j["sine_fit"] = to_json(s.sine_fit);
  j["velocity"] = to_json(s.velocity);
  j["gaps"] = to_json(s.gaps);
  return j;
}

json to_json(const PulseSummary& s) {
  json j;
  if (s.run) {
    const PulseRunSummary& r = *s.run;
    j["completed"] = r.completed;
    j["message"] = r.message;
    j["dt_s"] = r.dt_s;
    j["tc_s"] = r.tc_s;
    j["dt_limit_s"] = r.dt_limit_s;
    j["steps"] = r.steps;
    j["samples"] = r.samples;
    j["wall_time_s"] = r.wall_time_s;
    j["particle_steps_per_s"] = r.particle_steps_per_s;
    j["max_energy_error"] = r.max_energy_error;
    j["clapping_contacts"] = r.clapping_contacts;
    j["contacts_initial"] = r.contacts_initial;
    j["contacts_final"] = r.contacts_final;
  }
  if (s.coherent_average_of > 0) j["coherent_average_of"] = s.coherent_average_of;
  if (!s.run || s.run->completed) j["analysis"] = to_json(s.analysis);  // a failed run is not analysed
  return j;
}

namespace {

json to_json(const PolarisationSummary& s) {
  return {{"wave_speed_m_s", s.wave_speed_m_s},
          {"wave_speed_points", s.wave_speed_points},
          {"band_edge_khz", s.band_edge_khz},
          {"transmission_gaps", grainwave::to_json(s.transmission_gaps)},
          {"dominance_threshold", s.dominance_threshold},
          {"cutoff_gaps", grainwave::to_json(s.cutoff_gaps)},
          {"sine_fit", to_json(s.sine_fit)},
          {"velocity", to_json(s.velocity)}};
}

}  // namespace

json to_json(const ModesSummary& s) {
  json j;
  if (s.system) {
    j["dofs"] = s.system->dofs;
    j["dofs_per_particle"] = s.system->dofs_per_particle;
    j["rattlers_excluded"] = s.system->rattlers_excluded;
    j["prestress"] = s.system->prestress;
    j["frequency_bound_hz"] = s.system->frequency_bound_hz;
  }
  j["bins"] = {{"f_max_hz", s.bins.f_max_hz}, {"count", s.bins.count}, {"width_hz", s.bins.width_hz}};
  if (s.full) {
    const FullSpectrumSummary& f = *s.full;
    j["full"] = {{"solver", f.solver},
                 {"modes", f.modes},
                 {"seconds", f.seconds},
                 {"max_residual", f.max_residual},
                 {"lowest_hz", f.lowest_hz},
                 {"highest_hz", f.highest_hz},
                 {"p_transmission_gaps", grainwave::to_json(f.p_transmission_gaps)},
                 {"p_band_edge_khz", f.p_band_edge_khz},
                 {"dos_gaps", grainwave::to_json(f.dos_gaps)}};
  }
  if (s.kpm) {
    j["kpm"] = {{"moments", s.kpm->moments}, {"random_vectors", s.kpm->random_vectors}, {"seconds", s.kpm->seconds}};
    if (s.kpm->typical_dos_sites > 0)
      j["kpm"]["typical_dos"] = {{"sites", s.kpm->typical_dos_sites}, {"typical_to_mean", s.kpm->typical_to_mean}};
  }
  if (s.window) {
    const WindowSummary& w = *s.window;
    j["window"] = {{"solver", w.solver},   {"modes", w.modes},         {"target_hz", w.target_hz},
                   {"lowest", w.lowest},   {"seconds", w.seconds},     {"max_residual", w.max_residual},
                   {"lowest_hz", w.lowest_hz}, {"highest_hz", w.highest_hz}};
  }
  if (s.participation) {
    const ParticipationSummary& p = *s.participation;
    j["participation"] = {{"estimator", p.estimator},         {"f_min_hz", p.f_min_hz},
                          {"f_max_hz", p.f_max_hz},           {"bins", p.bins},
                          {"modes_per_slice", p.modes_per_slice}, {"band_modes", p.band_modes},
                          {"modes_found", p.modes_found},     {"slices", p.slices},
                          {"inertia_counts", p.inertia_counts}, {"solves", p.solves},
                          {"mean_pr", p.mean_pr},             {"max_residual", p.max_residual},
                          {"seconds", p.seconds}};
  }
  j["P"] = to_json(s.P);
  j["S"] = to_json(s.S);
  if (s.realisations > 0) j["realisations"] = s.realisations;
  return j;
}

json to_json(const CrosscheckSummary& s) {
  json j;
  j["table"] = json::array();
  for (const CrosscheckRow& r : s.table)
    j["table"].push_back({{"quantity", r.quantity},
                          {"pulse", r.pulse},
                          {"modes", r.modes},
                          {"unit", r.unit},
                          {"relative_difference", r.relative_difference}});
  j["pulse_gaps"] = to_json(s.pulse_gaps);
  j["modes_transmission_gaps"] = to_json(s.modes_transmission_gaps);
  if (s.modal) {
    const ModalSummary& m = *s.modal;
    j["modal"] = {{"modes", m.modes},
                  {"diagonalisation_s", m.diagonalisation_s},
                  {"quantity", m.quantity},
                  {"layer", m.layer},
                  {"relative_l2_difference_layer", m.relative_l2_difference_layer},
                  {"relative_l2_difference_max", m.relative_l2_difference_max},
                  {"clapping_contacts", m.clapping_contacts}};
  }
  return j;
}

namespace {

json to_json(const DispersionBranchSummary& b) {
  json j = {{"f0_hz", b.f0_hz}, {"speed_m_s", b.speed_m_s}, {"zone_boundary_polarisation", b.zone_boundary_polarisation}};
  if (b.closed_form_f0_hz && b.closed_form_speed_m_s)
    j["closed_form"] = {{"f0_hz", *b.closed_form_f0_hz},
                        {"speed_m_s", *b.closed_form_speed_m_s},
                        {"f0_relative_difference", std::abs(b.f0_hz / *b.closed_form_f0_hz - 1.0)},
                        {"speed_relative_difference", std::abs(b.speed_m_s / *b.closed_form_speed_m_s - 1.0)}};
  else
    j["closed_form_note"] = b.closed_form_note;
  return j;
}

}  // namespace

json to_json(const DispersionSummary& s) {
  return {{"path", s.path},
          {"points_per_segment", s.points_per_segment},
          {"q_points", s.q_points},
          {"branches", s.branches},
          {"rotations", s.rotations},
          {"prestress", s.prestress},
          {"law", s.law},
          {"P", to_json(s.P)},
          {"S", to_json(s.S)}};
}

json to_json(const RunSummary& s) {
  json j = to_json(s.header);
  if (s.packing) j["packing"] = to_json(*s.packing);
  if (s.modes) j["modes"] = to_json(*s.modes);
  if (s.pulse) j["pulse"] = to_json(*s.pulse);
  if (s.crosscheck) j["crosscheck"] = to_json(*s.crosscheck);
  if (s.dispersion) j["dispersion"] = to_json(*s.dispersion);
  if (!s.report.is_null()) j["report"] = s.report;
  if (!s.stages.empty()) {
    j["stages"] = json::array();
    double peak = 0.0;
    for (const StageUsage& u : s.stages) {
      j["stages"].push_back({{"stage", u.stage},
                             {"wall_time_s", u.wall_s},
                             {"peak_resident_gib", u.peak_resident_bytes / double(1ULL << 30)},
                             {"peak_since", u.peak_of_stage ? "stage start" : "process start"}});
      peak = std::max(peak, u.peak_resident_bytes);
    }
    // The run's peak: the largest of the stages' (the resets make the
    // process's own maximum, as /usr/bin/time reports it, the last stage's).
    j["peak_resident_gib"] = peak / double(1ULL << 30);
  }
  j["wall_time_s"] = s.wall_time_s;
  if (!s.directory.empty()) j["directory"] = s.directory;
  return j;
}

json to_json(const EnsembleSummary& s) {
  json j = to_json(s.header);
  j["packing"] = {{"coordination", s.coordination}, {"note", "mean over the realisations"}};
  j["pulse"] = to_json(s.pulse);
  j["modes"] = to_json(s.modes);
  if (s.dispersion) j["dispersion"] = to_json(*s.dispersion);
  j["report"] = s.report;
  j["realisations"] = json::array();
  for (const RunSummary& r : s.realisations) j["realisations"].push_back(to_json(r));
  j["wall_time_s"] = s.wall_time_s;
  return j;
}

}  // namespace grainwave
