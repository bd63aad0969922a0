// The pulse stage: the integrator's run on the relaxed packing (pulse.h5),
// then the signal analyses (analysis.h5).
#include "grainwave/run/pulse_stage.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "grainwave/fit/gaps.hpp"
#include "grainwave/io/pulse_file.hpp"
#include "grainwave/io/snapshot_file.hpp"
#include "grainwave/pulse/run_pulse.hpp"
#include "grainwave/run/crystal_theory.hpp"
#include "grainwave/run/stages.hpp"
#include "grainwave/util/progress.hpp"
#include "grainwave/version.hpp"

namespace fs = std::filesystem;

namespace grainwave {

PulseAnalysis analyse(const AnalysisConfig& a, const PulseResult& r) {
  if (r.n_samples < 4)
    throw std::runtime_error("pulse record too short to analyse (" + std::to_string(r.n_samples) + " samples)");
  const LayerSignal sig = layer_signal(r, a.quantity);
  TimeTransformOptions tt;
  tt.window = a.window;
  tt.baseline = a.baseline;
  PulseAnalysis out;
  AnalysisFile& f = out.file;
  f.quantity = to_string(a.quantity);
  f.window = to_string(a.window);
  f.baseline = to_string(a.baseline);
  f.unit = unit_of(a.quantity);
  f.spectrum_layer = std::min(a.layer, r.n_layers - 2);
  const TimeTransform x = time_transform(sig, tt);  // once, for the spectrum and both maps
  f.spectrum = power_spectrum(x, f.spectrum_layer);
  f.frequency_map = frequency_map(x);
  DispersionOptions dopt;
  dopt.time = tt;
  dopt.space = a.space;
  f.dispersion = dispersion_map(x, dopt);
  MeanWavenumberOptions mo;
  mo.cutoff_factor = a.cutoff_factor;
  mo.mean_f_max = a.cutoff_f_max;
  f.mean_wavenumber = mean_wavenumber(f.dispersion, mo);
  out.speed = wave_speed(f.mean_wavenumber, a.speed_f_min, a.speed_f_max);
  f.ridge = dispersion_ridge(f.dispersion, a.cutoff_factor);
  out.sine = fit::fit_ridge_sine(f.ridge, r.layer_spacing);
  f.velocity = fit::ridge_velocity(f.ridge);
  f.transmission = transmission(f.frequency_map, 1);
  out.highest_frequency_hz = highest_frequency(f.spectrum.frequency, f.spectrum.amplitude);
  out.gaps = fit::cutoff_gaps(f.mean_wavenumber.frequency, f.mean_wavenumber.k_mean,
                              a.cutoff_f_max > 0 ? a.cutoff_f_max : 1e300);
  return out;
}

PulseAnalysisSummary to_summary(const AnalysisConfig& a, const PulseAnalysis& an) {
  PulseAnalysisSummary j;
  j.quantity = an.file.quantity;
  j.window = an.file.window;
  j.baseline = an.file.baseline;
  j.space_transform = to_string(an.file.dispersion.space);
  j.dk_rad_m = an.file.dispersion.dk;
  j.df_hz = an.file.dispersion.df;
  j.spectrum_layer = an.file.spectrum_layer;
  j.highest_frequency_hz = an.highest_frequency_hz;
  j.cutoff_factor = a.cutoff_factor;
  j.cutoff_f_max_hz = a.cutoff_f_max;
  j.wave_speed_m_s = an.speed.speed;
  j.wave_speed_range_hz = {a.speed_f_min, a.speed_f_max};
  j.wave_speed_points = an.speed.points;
  j.wave_speed_r2 = an.speed.r2;
  const SineDispersionFit& s = an.sine;
  j.sine_fit = to_summary(s);
  j.velocity = to_summary(an.file.velocity, a.speed_f_min, a.speed_f_max);
  j.gaps = an.gaps;
  return j;
}

namespace {

/// The polarisation of the analysed quantity: S for an x component (sigma_xz, u_x, v_x), else P.
Polarisation analysed_polarisation(Quantity q) {
  return q == Quantity::sigma_xz || q == Quantity::u_x || q == Quantity::v_x ? Polarisation::S : Polarisation::P;
}

}  // namespace

PulseAnalysisSummary analyse_pulse(const Case& c, const PulseResult& r, const fs::path& dir) {
  PulseAnalysis an = analyse(c.analysis, r);
  if (const auto cf = crystal_closed_form(c, analysed_polarisation(c.analysis.quantity))) {
    an.file.crystal_f0_hz = cf->f0;
    an.file.crystal_speed_m_s = cf->speed;
  }
  write_analysis_h5((dir / "analysis.h5").string(), an.file, version, c.text);
  return to_summary(c.analysis, an);
}

namespace {

PulseRunSummary run_summary(const PulseResult& r) {
  PulseRunSummary j;
  j.completed = r.completed;
  j.message = r.message;
  j.dt_s = r.dt;
  j.tc_s = r.tc;
  j.dt_limit_s = r.dt_limit;
  j.steps = r.steps;
  j.samples = r.n_samples;
  j.wall_time_s = r.seconds;
  j.particle_steps_per_s = r.seconds > 0 ? double(r.particles) * r.steps / r.seconds : 0.0;
  j.max_energy_error = r.max_energy_error;
  j.clapping_contacts = r.clapping_contacts;
  j.contacts_initial = r.contacts_initial;
  j.contacts_final = r.contacts_final;
  return j;
}

}  // namespace

PulseSummary run_pulse_stage(const Case& c, const PreparedPacking& prep, const fs::path& dir, bool progress) {
  Progress line("pulse", progress);
  PulseOptions po = c.pulse;
  if (progress)
    po.progress = [&line](double t, double total) {
      char b[64];
      std::snprintf(b, sizeof b, "%.3g of %.3g ms simulated", 1e3 * t, 1e3 * total);
      line.update(t / total, b);
    };
  std::unique_ptr<SnapshotWriter> snapshots;
  if (po.snapshot_interval > 0.0) {
    snapshots = std::make_unique<SnapshotWriter>(dir);
    po.snapshot = [&snapshots](const Snapshot& s) { snapshots->write(s); };
  }
  const PulseResult r = run_pulse(prep.packing, c.contact, po, &prep.contacts);
  if (snapshots) snapshots->commit();
  write_pulse_h5((dir / "pulse.h5").string(), r,
                 {{"grainwave_version", version}, {"case", c.text}, {"case_path", c.path}});
  PulseSummary s;
  s.run = run_summary(r);
  if (!r.completed)
    throw PulseFailed("pulse run failed: " + r.message + " (recorded so far: " + (dir / "pulse.h5").string() +
                          "; not analysed)",
                      s);
  s.analysis = analyse_pulse(c, r, dir);
  return s;
}

}  // namespace grainwave
