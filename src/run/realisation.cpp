// One realisation of a case, read top to bottom as the story of a run.
#include "grainwave/run/realisation.hpp"

#include "grainwave/io/atomic_file.hpp"

#include <cstdio>
#include <mutex>
#include <system_error>

#include "grainwave/run/dispersion_stage.hpp"
#include "grainwave/run/figures.hpp"
#include "grainwave/run/report.hpp"
#include "grainwave/util/memory.hpp"
#include "grainwave/version.hpp"

namespace fs = std::filesystem;

namespace grainwave {

void print_case(const Case& c) {
  struct Flush {
    ~Flush() { std::fflush(stdout); }
  } flush;  // before the stages' progress lines on stderr
  const auto& f = c.packing.fcc;
  std::printf("case %s (%s)\n", c.name.c_str(), c.path.c_str());
  std::printf("  packing   FCC %d x %d x %d mobile layers (+2 fixed), a0 = %g m, rho = %g kg/m^3, overlap = %g m\n",
              f.nx, f.ny, f.nz, f.radius, f.density, f.overlap);
  std::printf("  radii     a0 + U(-Da, Da), Da = %g m (%g overlaps), seeds:", c.packing.radius_spread,
              c.packing.radius_spread / f.overlap);
  for (auto s : c.packing.seeds) std::printf(" %llu", (unsigned long long)s);
  std::printf("\n  contact   %s, k = %g N/m, k_H = %g N/m^1.5, tangential %s (k_t = %g N/m, mu = %g)\n",
              std::string(to_string(c.contact.normal)).c_str(), c.contact.k, c.contact.k_hertz,
              c.contact.tangential ? "on" : "off", c.contact.k_t, c.contact.mu);
  std::printf("  relax     %s, force tolerance %g x mean contact force\n", to_string(c.relax.method).c_str(),
              c.relax.force_tolerance);
  std::string path;
  for (const std::string& l : c.dispersion.path) path += (path.empty() ? "" : "-") + l;
  std::printf("  dispersion  q path %s, %d points per segment (%zu q points)\n", path.c_str(),
              c.dispersion.points_per_segment, (c.dispersion.path.size() - 1) * c.dispersion.points_per_segment + 1);
}

void print_stage_settings(const Case& c) {
  struct Flush {
    ~Flush() { std::fflush(stdout); }
  } flush;
  const PulseOptions& p = c.pulse;
  const SourceOptions& src = p.source;
  std::printf("  pulse     %s ", name(src.polarisation));
  if (src.kind == SourceKind::velocity_pulse)
    std::printf("velocity pulse v = %g m/s on layer %d", src.velocity, src.layer);
  else
    std::printf("tone burst f = %g Hz, A = %g m, %g cycles", src.frequency, src.amplitude, src.cycles);
  std::printf("; T = %g s, ", p.duration);
  if (p.dt > 0) std::printf("dt = %g s", p.dt);
  else std::printf("dt = tc / %g", p.dt_divisor);
  std::printf(", samples every %g s (%s), %s contacts, energy tolerance %g\n", p.record_interval,
              std::string(name(p.sampling)).c_str(), p.unilateral ? "unilateral" : "bonded", p.energy_tolerance);
  const AnalysisConfig& a = c.analysis;
  std::printf("  analysis  %s of layer %d, %s window, baseline %s, %s transform over layers, cut-off %g x mean "
              "|coefficient| below %g Hz, wave speed from %g-%g Hz\n",
              std::string(name(a.quantity)).c_str(), a.layer, std::string(name(a.window)).c_str(),
              std::string(name(a.baseline)).c_str(), std::string(name(a.space)).c_str(), a.cutoff_factor,
              a.cutoff_f_max, a.speed_f_min, a.speed_f_max);
  const ModesConfig& m = c.modes;
  std::printf("  modes     %s spectrum", m.spectrum.c_str());
  if (m.spectrum == "kpm") std::printf(" (%d moments, %d random vectors)", m.kpm_moments, m.kpm_vectors);
  std::printf(", solver %s, %d bins up to ", m.solver.c_str(), m.bins);
  if (m.f_max_hz > 0) std::printf("%g Hz", m.f_max_hz);
  else std::printf("1.02 x the highest mode");
  std::printf(", prestress %s; ", m.prestress ? "on" : "off");
  if (m.nev == 0) std::printf("no window of modes");
  else if (m.lowest) std::printf("window of the %d lowest modes", m.nev);
  else std::printf("window of %d modes near %g Hz", m.nev, m.target_hz);
  if (!m.vtk_modes.empty()) {
    std::printf(", VTK of modes");
    for (int i : m.vtk_modes) std::printf(" %d", i);
  }
  std::printf("\n");
}

void print_line(const std::string& line) {
  static std::mutex m;
  const std::lock_guard<std::mutex> lock(m);
  std::fputs((line + "\n").c_str(), stderr);
  std::fflush(stderr);
}

RunHeader run_header(const Case& c, const std::string& command) {
  return {version, command, fs::absolute(c.path).string(), c.name};
}

void prepare_output(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create output directory " + dir.string() + ": " + ec.message());
  // What a killed run left (its temporary files) goes before new work starts,
  // in the directory and in the folders the stages make in it (figures/,
  // seed-N/ of an ensemble, seed-N/figures/).
  remove_stale_temporaries(dir);
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (it.depth() >= 1) it.disable_recursion_pending();
    if (it->is_directory(ec) && !it->is_symlink(ec)) remove_stale_temporaries(it->path());
  }
}

StartedRun start_run(const Case& c, const fs::path& out, const RunOptions& o) {
  if (!o.quiet && o.describe) print_case(c);
  prepare_output(out);
  StartedRun r;
  r.summary.header = run_header(c, o.command);
  r.prep = prepare_packing(c, c.packing.seeds.front(), out, stage_progress(o));
  r.summary.packing = r.prep.summary;
  return r;
}

void finish_run(StartedRun& r, const fs::path& out) {
  r.summary.wall_time_s = r.clock.seconds();
  write_json_atomically(out / "summary.json", to_json(r.summary));
}

PulseSummary run_pulse_stage_or_record_failure(StartedRun& run, const Case& c, const fs::path& out, const RunOptions& o) {
  try {
    return run_pulse_stage(c, run.prep, out, stage_progress(o));
  } catch (PulseFailed& e) {
    // The run fails, but DIR/summary.json says how far it got and why.
    run.summary.pulse = e.summary;
    finish_run(run, out);
    throw;
  }
}

namespace {

/// The stage lines of a realisation: "== STAGE" as a stage starts and
/// "== STAGE: T s, peak resident memory M GiB" as it ends, or, for a
/// labelled realisation (one of several side by side), "LABEL: STAGE done,
/// T s" as it ends.  Every stage's wall time and peak memory go to usage().
/// The peak is reset at each stage start (util/memory.hpp) only when the
/// realisation runs alone: side by side, the others share the process.
class StageLines {
 public:
  explicit StageLines(const RunOptions& o) : o_(o) {}
  StageLines(const StageLines&) = delete;
  StageLines& operator=(const StageLines&) = delete;

  void operator()(const char* what) {
    finish();
    current_ = what;
    peak_of_stage_ = o_.label.empty() && reset_peak_resident();
    clock_.restart();
    if (stage_progress(o_)) std::fprintf(stderr, "== %s\n", what);
  }
  void finish() {
    if (!current_) return;
    const double t = clock_.seconds();
    const double peak = double(peak_resident_bytes());
    usage_.push_back({current_, t, peak, peak_of_stage_});
    char line[160];
    if (stage_progress(o_)) {
      std::snprintf(line, sizeof line, "== %s: %.1f s, peak resident memory %.2f GiB%s", current_, t,
                    peak / double(1ULL << 30), peak_of_stage_ ? "" : " (of the process so far)");
      print_line(line);
    } else if (!o_.quiet && !o_.label.empty()) {
      std::snprintf(line, sizeof line, "%.1f", t);
      print_line(o_.label + ": " + current_ + " done, " + line + " s");
    }
    current_ = nullptr;
  }
  const std::vector<StageUsage>& usage() const { return usage_; }

 private:
  const RunOptions& o_;
  const char* current_ = nullptr;
  bool peak_of_stage_ = false;
  Stopwatch clock_;
  std::vector<StageUsage> usage_;
};

}  // namespace

RunSummary run_realisation(const Case& c, const fs::path& out, const RunOptions& o) {
  StageLines stage(o);
  const bool progress = stage_progress(o);

  // The packing comes first: every other stage works on the same relaxed
  // state.  It is made once per parameter set and seed; a second run of an
  // unchanged case reuses DIR/packing.h5 instead of relaxing again.
  stage("packing");
  StartedRun run = start_run(c, out, o);
  RunSummary& s = run.summary;

  // The modes: the harmonic route.  K and M of the relaxed packing give the
  // DOS, the spectral function S(k, f) and its band gaps -- the predictions
  // that the pulse is checked against.  It runs before the pulse so that a
  // failing eigensolver stops the run before the long integration.
  stage("modes");
  s.modes = run_modes_stage(c, run.prep, out, progress);

  // The pulse: the time-domain route.  The integrator drives the bottom
  // wall and records every layer; the analysis turns the records into the
  // layer spectrum, the dispersion map, mean wavenumbers and gaps.
  stage("pulse");
  s.pulse = run_pulse_stage_or_record_failure(run, c, out, o);

  // The join of the two routes: wave speed and band edge measured by the
  // pulse beside their prediction from the modes (and, with --modal, the
  // recorded signals against the modal superposition).
  stage("cross-check");
  s.crosscheck = run_crosscheck_stage(c, run.prep, *s.pulse, *s.modes, out, o.modal, progress);

  // The dispersion of the ideal crystal of the case's particles and law:
  // the theory the measured branches are drawn against (cheap, no packing).
  stage("dispersion");
  s.dispersion = run_dispersion_stage(c, out);

  // The figures are drawn from the files just written (pulse.h5,
  // analysis.h5, modes.h5), so that `grainwave figures DIR` redraws them
  // alike from a finished run.
  stage("figures");
  const auto figures = write_figures(out, c.name);

  // The report compares every measured quantity with the paper's value and
  // embeds the figures; its table also goes into summary.json.
  stage("report");
  s.report = write_report(c, s, out, figures);
  stage.finish();
  s.stages = stage.usage();
  finish_run(run, out);
  return s;
}

}  // namespace grainwave
