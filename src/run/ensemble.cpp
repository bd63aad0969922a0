// Ensembles: the averages of several realisations and the run that makes them.
#include "grainwave/run/ensemble.hpp"

#include "grainwave/run/dispersion_stage.hpp"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string_view>

#include "grainwave/io/modes_file.hpp"
#include "grainwave/io/pulse_file.hpp"
#include "grainwave/run/figures.hpp"
#include "grainwave/run/modes_stage.hpp"
#include "grainwave/run/report.hpp"
#include "grainwave/run/stages.hpp"
#include "grainwave/util/threads.hpp"
#include "grainwave/version.hpp"

namespace fs = std::filesystem;

namespace grainwave {

namespace {

/// The sample times are the realisations' shared grid (same count and
/// interval, checked below): kept from the first, not averaged.
bool is_sample_time(const char* name) { return std::string_view(name) == "time"; }

/// The recorded signal `name` of r (for_each_signal's names).
const PulseResult::Samples& signal_of(const PulseResult& r, const char* name) {
  const PulseResult::Samples* found = nullptr;
  for_each_signal(r, [&](const char* n, const char*, const PulseResult::Samples& v) {
    if (std::string_view(n) == name) found = &v;
  });
  return *found;
}

}  // namespace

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
    for_each_signal(a, [&r](const char* name, const char*, PulseResult::Samples& acc) {
      if (is_sample_time(name)) return;
      const PulseResult::Samples& v = signal_of(r, name);
      for (std::size_t k = 0; k < acc.size(); ++k) acc[k] += v[k];
    });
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
  for_each_signal(a, [inv](const char* name, const char*, PulseResult::Samples& acc) {
    if (!is_sample_time(name))
      for (double& x : acc) x *= inv;
  });
  a.injected_energy *= inv;
  a.message = "coherent average of " + std::to_string(runs.size()) + " realisations (counts summed)";
  return a;
}

namespace {

/// Adds the densities v [rows][n] given on the bin centres fr, linearly
/// interpolated onto the centres f (zero outside fr's range), to acc [rows][nb].
void add_resampled(const std::vector<double>& f, const std::vector<double>& fr, const std::vector<double>& v,
                   std::size_t rows, std::vector<double>& acc) {
  const std::size_t nb = f.size(), n = fr.size();
  const double w = fr[1] - fr[0];
  for (std::size_t b = 0; b < nb; ++b) {
    const double x = (f[b] - fr[0]) / w;  // fractional source bin
    if (x < -0.5 || x > double(n) - 0.5) continue;
    const std::size_t i0 = x <= 0 ? 0 : std::min<std::size_t>(std::size_t(x), n - 1);
    const std::size_t i1 = std::min(i0 + 1, n - 1);
    const double t = std::clamp(x - double(i0), 0.0, 1.0);
    for (std::size_t r = 0; r < rows; ++r) acc[r * nb + b] += (1 - t) * v[r * n + i0] + t * v[r * n + i1];
  }
}

SpectralFunction spectral_function_of(const std::vector<double>& k, const std::vector<double>& S,
                                      const FrequencyBins& bins) {
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  SpectralFunction s;
  s.k = Eigen::Map<const Eigen::VectorXd>(k.data(), Eigen::Index(k.size()));
  s.bins = bins;
  s.S = Eigen::Map<const RowMajor>(S.data(), Eigen::Index(k.size()), Eigen::Index(bins.nbins));
  return s;
}

}  // namespace

ModesSummary average_modes(const Case& c, const std::vector<fs::path>& files, const fs::path& dir) {
  if (files.empty()) throw std::invalid_argument("average_modes: no modes.h5 files");
  // The first realisation's grid; the others' densities are interpolated
  // linearly onto it (their f_max differ by the disorder; zero beyond it).
  ModesSpectra avg = read_modes_spectra(files.front().string());
  const std::vector<double>& f = avg.frequency;
  if (f.size() < 2) throw std::runtime_error(files.front().string() + ": spectral/frequency has fewer than 2 bins");
  FrequencyBins bins = make_bins(f.size() * (f[1] - f[0]), int(f.size()));
  const std::size_t nb = f.size(), nk = avg.k.size();
  avg.dos.assign(nb, 0.0);
  avg.S_P.assign(nk * nb, 0.0);
  avg.S_S.assign(nk * nb, 0.0);
  for (const auto& path : files) {
    const ModesSpectra in = read_modes_spectra(path.string());
    if (in.k.size() != nk)
      throw std::runtime_error(path.string() + ": spectral/k differs from " + files.front().string() +
                               " (realisations of an ensemble share the lattice)");
    add_resampled(f, in.frequency, in.dos, 1, avg.dos);
    add_resampled(f, in.frequency, in.S_P, nk, avg.S_P);
    add_resampled(f, in.frequency, in.S_S, nk, avg.S_S);
  }
  const double inv = 1.0 / double(files.size());
  for (auto* v : {&avg.dos, &avg.S_P, &avg.S_S})
    for (double& x : *v) x *= inv;

  ModesFileWriter out((dir / "modes.h5").string(), version, c.text);
  out.ensemble_note("average of the DOS and spectral functions of " + std::to_string(files.size()) +
                    " realisations, on the first one's frequency grid");
  out.grid(avg.k, f);
  out.spectra(avg.dos, avg.S_P, avg.S_S, nk, nb);
  ModesSummary s;
  analyse_spectral_functions(c, spectral_function_of(avg.k, avg.S_P, bins), spectral_function_of(avg.k, avg.S_S, bins),
                             bins, out, s);
  out.commit();
  s.realisations = files.size();
  s.bins = to_summary(bins);
  return s;
}

namespace {

// FFTW's planner (plan creation and destruction) is not thread-safe; the
// analyses of realisations running side by side plan their transforms under
// one lock, through the planner hooks FFTW exports since 3.3.9
// (api/apiplan.c; the fftw3.h of Debian's 3.3.10 does not declare them).
// Weak: without them the realisations run one after the other.  Executing a
// plan needs no lock; the plans (FFTW_ESTIMATE) are the same either way.
extern "C" void fftw_set_planner_hooks(void (*before)(), void (*after)()) __attribute__((weak));

std::mutex fftw_planner;
extern "C" void lock_fftw_planner() { fftw_planner.lock(); }
extern "C" void unlock_fftw_planner() { fftw_planner.unlock(); }

/// Installs the planner lock once; false when this FFTW has no hooks.
bool make_fftw_planner_thread_safe() {
  if (!fftw_set_planner_hooks) return false;
  static std::once_flag once;
  std::call_once(once, [] { fftw_set_planner_hooks(lock_fftw_planner, unlock_fftw_planner); });
  return true;
}

/// Whether the realisations may run side by side: more than one thread and
/// one realisation, no ARPACK (its reverse-communication routines keep
/// their state in Fortran SAVE variables: one solve at a time per process),
/// and a thread-safe FFTW planner.
bool realisations_in_parallel(const Case& c) {
  return threads() > 1 && c.packing.seeds.size() > 1 && c.modes.solver != "arpack" &&
         make_fftw_planner_thread_safe();
}

/// Every realisation into out/seed-N, up to threads() at a time
/// (parallel_tasks); each writes only its own directory and its own slot of
/// the result.  Run side by side, a realisation's own loops run on its
/// thread alone (parallel_chunks inside a parallel region), the libraries
/// single-threaded (the threaded OpenBLAS must not be called with several
/// threads from inside an OpenMP region), and each finished stage is one
/// line "seed N: STAGE done, T s".  A failure is rethrown after all have
/// finished: the one of the earliest realisation in the case's order.
std::vector<RunSummary> run_realisations(const Case& c, const fs::path& out, const RunOptions& o) {
  const std::size_t n = c.packing.seeds.size();
  const bool parallel = realisations_in_parallel(c);
  std::vector<RunSummary> runs(n);
  std::vector<std::exception_ptr> errors(n);
  std::optional<ScopedLibraryThreads> one;
  if (parallel) {
    one.emplace(1);
    if (!o.quiet)
      std::fprintf(stderr, "== %zu realisations, up to %d side by side -> %s/seed-N\n", n,
                   int(std::min<std::size_t>(std::size_t(threads()), n)), out.string().c_str());
  }
  auto one_realisation = [&](int i) {
    Case ci = c;
    ci.packing.seeds = {c.packing.seeds[std::size_t(i)]};
    const std::string seed = std::to_string(ci.packing.seeds.front());
    const fs::path dir = out / ("seed-" + seed);
    if (!o.quiet && !parallel)
      std::fprintf(stderr, "== realisation %d of %zu (seed %s) -> %s\n", i + 1, n, seed.c_str(),
                   dir.string().c_str());
    RunOptions oi = o;
    oi.describe = false;
    if (parallel) oi.label = "seed " + seed;
    try {
      runs[std::size_t(i)] = run_realisation(ci, dir, oi);
      runs[std::size_t(i)].directory = dir.filename().string();
    } catch (const std::exception& e) {
      if (parallel && !o.quiet) print_line(oi.label + ": failed: " + e.what());
      errors[std::size_t(i)] = std::current_exception();
    } catch (...) {
      errors[std::size_t(i)] = std::current_exception();
    }
  };
  if (parallel) {
    parallel_tasks(int(n), one_realisation);
  } else {
    // One after the other, the first failure stops the ensemble.
    for (std::size_t i = 0; i < n; ++i) {
      one_realisation(int(i));
      if (errors[i]) break;
    }
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  return runs;
}

}  // namespace

EnsembleSummary run_ensemble(const Case& c, const fs::path& out, const RunOptions& o) {
  const Stopwatch clock;
  if (!o.quiet) print_case(c);
  prepare_output(out);
  const std::size_t n = c.packing.seeds.size();
  EnsembleSummary s;
  s.realisations = run_realisations(c, out, o);
  // The averages, in the case's order of the realisations whatever order
  // they finished in: the same sums, the same bits, for any thread count.
  std::vector<PulseResult> pulses;
  std::vector<fs::path> modes_files;
  double mean_c = 0;
  for (const RunSummary& r : s.realisations) {
    mean_c += r.packing->coordination / double(n);
    pulses.push_back(read_pulse_h5((out / r.directory / "pulse.h5").string()));
    modes_files.push_back(out / r.directory / "modes.h5");
  }
  if (!o.quiet) std::fprintf(stderr, "== ensemble of %zu: averages, figures, report\n", n);
  s.header = run_header(c, o.command);
  s.coordination = mean_c;
  const PulseResult average = average_pulses(pulses);
  pulses.clear();
  write_pulse_h5((out / "pulse.h5").string(), average,
                 {{"grainwave_version", version}, {"case", c.text}, {"case_path", c.path},
                  {"ensemble", average.message}});
  s.pulse.coherent_average_of = n;
  s.pulse.analysis = analyse_pulse(c, average, out);
  s.modes = average_modes(c, modes_files, out);
  s.dispersion = run_dispersion_stage(c, out);  // the crystal's branches, drawn over the averaged maps too
  const auto figures = write_figures(out, c.name + " (ensemble average of " + std::to_string(n) + ")");
  s.report = write_ensemble_report(c, s, s.realisations, out, figures);
  s.wall_time_s = clock.seconds();
  write_json_atomically(out / "summary.json", to_json(s));
  return s;
}

nlohmann::json run_case(const Case& c, const fs::path& out, const RunOptions& o) {
  if (c.packing.seeds.size() > 1) return run_ensemble(c, out, o).report;
  return run_realisation(c, out, o).report;
}

}  // namespace grainwave
