// grainwave command-line tool: the verbs' arguments (CLI11), their calls into
// run/ (stages, realisation, ensemble, validation) and what they print.
// Exit codes: 0 success, 1 numerical or I/O failure, 2 bad input or usage.
// Global options (--threads, --library-threads, -q, --version) are taken before or after the verb.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <nlohmann/json.hpp>

#include "grainwave/io/console.hpp"
#include "grainwave/io/h5.hpp"
#include "grainwave/io/pulse_file.hpp"
#include "grainwave/mpi/module.hpp"
#include "grainwave/run/case.hpp"
#include "grainwave/run/dispersion_stage.hpp"
#include "grainwave/run/limits.hpp"
#include "grainwave/io/atomic_file.hpp"
#include "grainwave/run/ensemble.hpp"
#include "grainwave/run/figures.hpp"
#include "grainwave/run/lammps_handoff.hpp"
#include "grainwave/run/realisation.hpp"
#include "grainwave/run/report.hpp"
#include "grainwave/run/stages.hpp"
#include "grainwave/run/validation.hpp"
#include "grainwave/util/memory.hpp"
#include "grainwave/util/threads.hpp"
#include "grainwave/util/timer.hpp"
#include "grainwave/version.hpp"
#ifdef GRAINWAVE_MPI
#include "grainwave/run/modes_stage.hpp"
#include "mpi_module.hpp"
#endif

namespace fs = std::filesystem;
using namespace grainwave;
using json = nlohmann::json;

namespace {

std::string command_line;

/// From this size on a stage runs with huge pages for every large array
/// (docs/performance.md, "Huge pages": 1.2-1.45x at 5e4-2e5 particles).
/// Below it the gain is a few per cent (3 % on the modes of
/// cases/default.toml, none on the 0.45 s pulse of bench/vs_lammps.sh) and
/// the restart costs ~0.02 s.
constexpr double huge_pages_min_particles = 10000;

/// A stage on a large packing: huge pages for malloc's blocks (a restart of
/// this program; util/memory.hpp).  A case that does not load is left to
/// the verb, which says why.
void restart_for_large_case(const std::string& case_path, char** argv) {
  if (case_path.empty() || mpi::launched_by_mpi()) return;  // the launcher's processes stay as it started them
  try {
    if (estimate_resources(load_case(case_path)).particles >= huge_pages_min_particles) restart_with_huge_pages(argv);
  } catch (const std::exception&) {
  }
}

RunOptions options(bool quiet, bool modal = false) {
  RunOptions o;
  o.command = command_line;
  o.quiet = quiet;
  o.modal = modal;
  return o;
}

/// The case, refused (CaseError) when a stage would not fit the machine.
Case load_checked(const std::string& case_path, bool dense_crosscheck = false) {
  Case c = load_case(case_path);
  check_resources(c, dense_crosscheck);
  return c;
}

void print_estimates(const Case& c) {
  const ResourceEstimate e = estimate_resources(c);
  const double limit = memory_limit_bytes();
  std::printf("  estimates (memory of the large arrays; limit %s; time from the cost models of docs/performance.md):\n",
              format_bytes(limit).c_str());
  for (const StageEstimate& s : e.stages)
    std::printf("    %-36s memory %9s  time %-10s (%.3g %s; %s)%s\n", s.stage.c_str(), format_bytes(s.bytes).c_str(),
                format_seconds(s.seconds).c_str(), s.work, s.work_unit.c_str(), s.basis.c_str(),
                s.bytes <= limit ? "" : s.checked ? "  DOES NOT FIT" : "  does not fit: crosscheck --modal refused");
}

int cmd_check(const std::string& case_path) {
  Case c = load_case(case_path);
  print_case(c);
  print_stage_settings(c);
  print_estimates(c);
  check_resources(c);
#ifdef GRAINWAVE_MPI
  // solver = "slepc": the module must open (it is not needed for anything else)
  if (c.modes.solver == "slepc") cli::open_mpi_module();
#endif
  // Build (not relax) the packing: catches problems of the geometry too.
  Packing p = make_packing(c, c.packing.seeds.front());
  std::printf("  %zu particles (%zu mobile); case is valid\n", p.size(), p.mobile_count());
  return 0;
}

void print_packing(std::uint64_t seed, const PreparedPacking& r) {
  std::printf("seed %llu: %s; max force %.3e N (%.2e of mean %.4g N); C = %.4f, rattlers %zu; "
              "sigma_zz0(layer 1) = %.2f Pa\n",
              (unsigned long long)seed,
              r.reused                  ? "reused packing.h5 (same parameters)"
              : r.relax.method == "none" ? "not relaxed ([relax] method = \"none\")"
                                         : ("relaxed by " + r.relax.method + " in " + std::to_string(r.relax.steps) +
                                            " steps, " + std::to_string(r.relax.seconds) + " s")
                                               .c_str(),
              r.structure.max_force, r.structure.max_force / r.structure.mean_contact_force,
              r.structure.mean_contact_force, r.structure.coordination, r.structure.rattlers, r.structure.sigma_zz[1]);
}

int cmd_pack(const std::string& case_path, const fs::path& out, bool quiet) {
  const Stopwatch clock;
  Case c = load_checked(case_path);
  if (!quiet) print_case(c);
  prepare_output(out);
  json top = to_json(run_header(c, command_line));
  const bool ensemble = c.packing.seeds.size() > 1;
  std::vector<double> coordination;
  for (auto seed : c.packing.seeds) {
    const fs::path dir = ensemble ? out / ("seed-" + std::to_string(seed)) : out;
    PreparedPacking r = prepare_packing(c, seed, dir, !quiet);
    coordination.push_back(r.structure.coordination);
    if (!quiet) print_packing(seed, r);
    if (ensemble) {
      r.summary.directory = dir.filename().string();
      write_json_atomically(dir / "summary.json", to_json(r.summary));
      top["realisations"].push_back(to_json(r.summary));
    } else {
      top.update(to_json(r.summary));
    }
  }
  if (ensemble) {
    const Spread z = spread(coordination);
    top["ensemble"] = {{"seeds", c.packing.seeds}, {"coordination_mean", z.mean}, {"coordination_sd", z.sd}};
    std::printf("ensemble of %zu: C = %.4f +- %.4f (sample sd)\n", coordination.size(), z.mean, z.sd);
  }
  top["wall_time_s"] = clock.seconds();
  write_json_atomically(out / "summary.json", top);
  std::printf("wrote %s\n", (out / "summary.json").string().c_str());
  return 0;
}

/// A case for the verbs that analyse one realisation.
Case load_single_case(const std::string& case_path, const std::string& verb, bool dense_crosscheck = false) {
  Case c = load_checked(case_path, dense_crosscheck);
  if (c.packing.seeds.size() != 1)
    throw CaseError(c.path + ": [packing] seeds: the " + verb + " verb works on one realisation; give a single seed");
  return c;
}

int cmd_pulse(const std::string& case_path, const fs::path& out, bool quiet) {
  const Case c = load_single_case(case_path, "pulse");
  StartedRun run = start_run(c, out, options(quiet));
  const PulseSummary& p = *(run.summary.pulse = run_pulse_stage_or_record_failure(run, c, out, options(quiet)));
  finish_run(run, out);
  const PulseAnalysisSummary& a = p.analysis;
  std::printf("pulse: %ld steps of %.3g s, %lld clapping contacts, energy error %.2e; highest frequency %.2f kHz, "
              "V (%.0f-%.0f kHz slope) = %.1f m/s, sine fit f0 = %.2f kHz, V = w0 h/2 = %.1f m/s\n",
              p.run->steps, p.run->dt_s, (long long)p.run->clapping_contacts, p.run->max_energy_error,
              a.highest_frequency_hz / 1e3, c.analysis.speed_f_min / 1e3, c.analysis.speed_f_max / 1e3,
              a.wave_speed_m_s, a.sine_fit.f0_hz / 1e3, a.sine_fit.speed_m_s);
  std::printf("wrote %s (pulse.h5, analysis.h5)\n", (out / "summary.json").string().c_str());
  return 0;
}

#ifdef GRAINWAVE_MPI
/// Under mpirun: rank 0 tells the other ranks to stop when the verb ends (or throws).
class StopWorkers {
 public:
  explicit StopWorkers(const mpi::Module& module) : module_(module) {}
  ~StopWorkers() { module_.stop(); }
  StopWorkers(const StopWorkers&) = delete;
  StopWorkers& operator=(const StopWorkers&) = delete;

 private:
  const mpi::Module& module_;
};
#endif

int cmd_modes(const std::string& case_path, const fs::path& out, bool quiet) {
  const Case c = load_single_case(case_path, "modes");  // every rank reads and validates the case
#ifdef GRAINWAVE_MPI
  // solver = "slepc": rank 0 runs the stage and writes; the others answer its
  // commands (src/mpi, the module opened now if mpirun did not start us).
  const bool distributed = c.modes.solver == "slepc";
  const mpi::Module* module = distributed ? &cli::open_mpi_module() : cli::opened_mpi_module();
  if (cli::mpi_rank() > 0) return distributed ? module->serve(c.contact) : 0;
  std::optional<StopWorkers> stop_workers;
  if (distributed) {
    set_distributed_modes_route({module->share, module->kpm, module->modes_window, module->slices});
    stop_workers.emplace(*module);
  }
#endif
  StartedRun run = start_run(c, out, options(quiet));
  const ModesSummary& m = *(run.summary.modes = run_modes_stage(c, run.prep, out, !quiet));
  finish_run(run, out);
  std::printf("modes: %zu DOFs (%zu rattlers excluded); P: band edge %.2f kHz, V = %.1f m/s; S: band edge %.2f kHz, "
              "V = %.1f m/s\n",
              m.system->dofs, m.system->rattlers_excluded, m.P.band_edge_khz, m.P.wave_speed_m_s, m.S.band_edge_khz,
              m.S.wave_speed_m_s);
  std::printf("wrote %s (modes.h5, dos.csv)\n", (out / "summary.json").string().c_str());
  return 0;
}

int cmd_crosscheck(const std::string& case_path, const fs::path& out, bool quiet, bool modal) {
  const Case c = load_single_case(case_path, "crosscheck", modal);
  if (modal && c.contact.tangential)
    throw CaseError(c.path + ": [contact] tangential = true: the modal superposition is frictionless only; use --no-modal");
  if (modal && c.pulse.source.kind != SourceKind::velocity_pulse)
    throw CaseError(c.path + ": [pulse] source: the modal superposition needs the velocity pulse; use --no-modal");
  StartedRun run = start_run(c, out, options(quiet, modal));
  RunSummary& s = run.summary;
  s.pulse = run_pulse_stage_or_record_failure(run, c, out, options(quiet, modal));
  s.modes = run_modes_stage(c, run.prep, out, !quiet);
  const CrosscheckSummary& x = *(s.crosscheck = run_crosscheck_stage(c, run.prep, *s.pulse, *s.modes, out, modal, !quiet));
  finish_run(run, out);
  std::printf("%-58s %12s %12s %10s\n", "quantity", "pulse", "modes", "rel. diff");
  for (const CrosscheckRow& r : x.table)
    std::printf("%-58s %12.4g %12.4g %10.2e  [%s]\n", r.quantity.c_str(), r.pulse, r.modes, r.relative_difference,
                r.unit.c_str());
  if (x.modal)
    std::printf("modal superposition vs integrator, %s of layer %d: relative L2 difference %.3e (max over layers %.3e), "
                "%lld clapping contacts\n",
                x.modal->quantity.c_str(), x.modal->layer, x.modal->relative_l2_difference_layer,
                x.modal->relative_l2_difference_max, (long long)x.modal->clapping_contacts);
  std::printf("wrote %s\n", (out / "summary.json").string().c_str());
  return 0;
}

int cmd_run(const std::string& case_path, const fs::path& out, bool quiet, bool modal) {
  const Case c = load_checked(case_path, modal);
  if (modal && (c.contact.tangential || c.pulse.source.kind != SourceKind::velocity_pulse))
    throw CaseError(c.path + ": --modal needs frictionless contacts and the velocity pulse");
  run_case(c, out, options(quiet, modal));
  std::printf("%s: report %s (and report.html), figures in %s, data in summary.json\n", c.name.c_str(),
              (out / "report.md").string().c_str(), (out / "figures").string().c_str());
  return 0;
}

int cmd_dispersion(const std::string& case_path, const fs::path& out, bool quiet) {
  const Stopwatch clock;
  const Case c = load_case(case_path);  // no packing: the crystal only
  if (!quiet) print_case(c);
  prepare_output(out);
  RunSummary s;
  s.header = run_header(c, command_line);
  const DispersionSummary& d = *(s.dispersion = run_dispersion_stage(c, out));
  const auto figures = write_figures(out, c.name);
  s.wall_time_s = clock.seconds();
  write_json_atomically(out / "summary.json", to_json(s));
  std::printf("dispersion: %d branches at %zu q points; Gamma-Z: P f0 = %.6f Hz, V = %.6f m/s; S f0 = %.6f Hz, "
              "V = %.6f m/s\n",
              d.branches, d.q_points, d.P.f0_hz, d.P.speed_m_s, d.S.f0_hz, d.S.speed_m_s);
  std::printf("wrote %s (dispersion.h5, dispersion.csv, %s)\n", (out / "summary.json").string().c_str(),
              figures.empty() ? "no figure" : figures.front().filename().string().c_str());
  return 0;
}

int cmd_validate(const fs::path& cases_dir, const fs::path& out, const fs::path& doc, bool quiet) {
  const ValidationResult v = validate_cases(cases_dir, out, doc, command_line, quiet);
  std::printf("validate: %zu cases, %d agree, %d differ; wrote %s\n", v.cases, v.agree, v.differ, doc.string().c_str());
  return 0;
}

int cmd_figures(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw CaseError(dir.string() + ": not a directory of results");
  std::string title = dir.filename().string();
  if (fs::exists(dir / "summary.json")) {
    std::ifstream in(dir / "summary.json");
    const json j = json::parse(in, nullptr, false);
    if (!j.is_discarded() && j.is_object() && j.contains("name") && j["name"].is_string())
      title = j["name"].get<std::string>();
  }
  const auto made = write_figures(dir, title);
  if (made.empty()) throw CaseError(dir.string() + ": no pulse.h5 + analysis.h5 or modes.h5 to draw");
  for (const auto& p : made) std::printf("wrote %s\n", p.string().c_str());
  return 0;
}

int cmd_analyse(const fs::path& dir, const std::string& case_override) {
  const fs::path pulse = dir / "pulse.h5";
  if (!fs::exists(pulse)) throw CaseError(pulse.string() + ": no pulse record here (run `grainwave pulse CASE -o DIR` first)");
  Case c;
  if (!case_override.empty()) {
    c = load_case(case_override);
  } else {
    const H5File f = H5File::open(pulse.string());
    // Fixed or variable length (h5py): an empty text is a case of defaults, as in a file.
    const std::string text = f.read_string_attribute("case");
    c = parse_stored_case(text, f.read_string_attribute("case_path"), pulse.string());
  }
  const PulseAnalysisSummary a = analyse_pulse(c, read_pulse_h5(pulse.string()), dir);
  // The rest of an existing summary.json stays as it is.
  json top;
  if (fs::exists(dir / "summary.json")) {
    std::ifstream in(dir / "summary.json");
    top = json::parse(in, nullptr, false);
    if (top.is_discarded()) top = json::object();
  }
  top["pulse"]["analysis"] = to_json(a);
  top["analyse_command"] = command_line;
  write_json_atomically(dir / "summary.json", top);
  std::printf("analysis: highest frequency %.2f kHz, V = %.1f m/s (%s window, %s transform); wrote %s\n",
              a.highest_frequency_hz / 1e3, a.wave_speed_m_s, a.window.c_str(), a.space_transform.c_str(),
              (dir / "analysis.h5").string().c_str());
  return 0;
}

int cmd_export_lammps(const std::string& case_path, const fs::path& out, bool quiet) {
  const Case c = load_single_case(case_path, "export-lammps");
  if (!quiet) print_case(c);
  const LammpsExport e = export_lammps(c, out, !quiet);
  std::printf("export-lammps: %zu particles, %ld steps of %.6g s (%s); run in %s: mpirun -np N lmp -in %s, then "
              "grainwave import-lammps %s\n",
              e.particles, e.deck.steps, e.deck.dt, e.reused ? "packing reused" : "packing relaxed",
              out.string().c_str(), lammps_deck_file, out.string().c_str());
  return 0;
}

int cmd_import_lammps(const fs::path& dir) {
  const PulseResult r = import_lammps(dir);
  std::printf("import-lammps: %zu samples of %d layers from %ld LAMMPS steps; wrote %s (grainwave analyse %s next)\n",
              r.n_samples, r.n_layers, r.steps, (dir / "pulse.h5").string().c_str(), dir.string().c_str());
  return 0;
}

const char* const exit_codes =
    "Exit codes: 0 success; 1 a run failed (numerical trouble, I/O); 2 bad input (case file, data file, "
    "arguments), nothing written.\n";

/// The options every verb takes, on the application and on each verb, so
/// that they may stand before or after the verb and show in its --help.
void add_global_options(CLI::App& a, int& threads, int& library_threads, bool& quiet) {
  const std::string v = "grainwave " + std::string(version);
  if (!a.get_option_no_throw("--version")) a.set_version_flag("--version", v, "print \"" + v + "\" and exit");
  if (!a.get_option_no_throw("--threads"))
    a.add_option("--threads", threads,
                 "threads of grainwave's own loops (realisations of an ensemble, DEM forces, KPM, assembly of K); "
                 "results do not depend on it (default: the cores available, " + std::to_string(available_cores()) +
                     ")")
        ->check(CLI::Range(1, 4096));
  if (!a.get_option_no_throw("--library-threads"))
    a.add_option("--library-threads", library_threads,
                 "threads of the numerical libraries (OpenBLAS, LAPACK, CHOLMOD); they change only the window of "
                 "modes in its last bits (docs/performance.md); on a shared machine more than 1 is often slower "
                 "(default: 1)")
        ->check(CLI::Range(1, 4096));
  if (!a.get_option_no_throw("--quiet")) a.add_flag("-q,--quiet", quiet, "print nothing but errors");
}

/// `grainwave bogus`: the word that is no verb, and the verbs; exit code 2.
int unknown_verb(const CLI::App& app) {
  std::string word, verbs, options;
  for (const std::string& a : app.remaining(false)) {
    if (word.empty() && !a.empty() && a[0] != '-') word = a;
    if (!a.empty() && a[0] == '-') options += (options.empty() ? "" : " ") + a;
  }
  for (const CLI::App* v : app.get_subcommands([](const CLI::App*) { return true; }))
    verbs += (verbs.empty() ? "" : ", ") + v->get_name();
  if (word.empty() && !options.empty())
    std::fprintf(stderr, "grainwave: error: unknown option %s; a verb is required; the verbs: %s (grainwave --help)\n",
                 options.c_str(), verbs.c_str());
  else if (word.empty())
    std::fprintf(stderr, "grainwave: error: a verb is required; the verbs: %s (grainwave --help)\n", verbs.c_str());
  else
    std::fprintf(stderr, "grainwave: error: unknown verb '%s'; the verbs: %s (grainwave --help)\n", word.c_str(),
                 verbs.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
#ifdef GRAINWAVE_MPI
  // MPI, PETSc and SLEPc live in a module opened only when needed
  // (grainwave/mpi/module.hpp): now under mpirun, else for solver = "slepc".
  const cli::MpiModuleSession mpi_session(&argc, &argv);
  if (!mpi_session.error().empty()) {
    if (mpi::launcher_rank() == 0) std::fprintf(stderr, "grainwave: failed: %s\n", mpi_session.error().c_str());
    return 1;
  }
  // Output from rank 0 only: the other ranks print nothing (not even errors:
  // they read the same case and fail alike).
  if (cli::mpi_rank() > 0) discard_standard_output();
  const bool speaks = cli::mpi_rank() == 0;
#else
  const bool speaks = true;
#endif
  install_interrupt_cleanup();
  for (int i = 0; i < argc; ++i) command_line += (i ? " " : "") + std::string(argv[i]);
  CLI::App app{"grainwave " + std::string(version) +
                   ": lattice dynamics and sound waves in granular packings (SI units throughout)",
               "grainwave"};
  app.require_subcommand(1);
  // Inherited by the verbs added below: an option a verb does not know goes
  // to the application, and the help of every verb ends with the exit codes.
  app.fallthrough();
  app.footer(exit_codes);
  int threads = available_cores(), library_threads = 1;
  bool quiet = false;
  add_global_options(app, threads, library_threads, quiet);

  std::string case_path;
  fs::path out;
  auto* check = app.add_subcommand("check", "validate a case file and print what it asks for");
  check->add_option("CASE", case_path, "case file (TOML)")->required();
  // Verbs that read a case and write an output directory.
  auto case_verb = [&](const char* name, const char* help) {
    auto* v = app.add_subcommand(name, help);
    v->add_option("CASE", case_path, "case file (TOML)")->required();
    v->add_option("-o,--output", out, "output directory (created)")->required();
    return v;
  };
  auto* pack = case_verb("pack", "build and relax the packing(s) of a case; write packing.h5, packing.data, summary.json");
  auto* pulse = case_verb("pulse", "relax (or reuse) the packing, run the DEM pulse, record every layer, analyse; "
                                   "write pulse.h5, analysis.h5, summary.json");
  auto* modes = case_verb("modes", "relax (or reuse) the packing, build K and M, compute the DOS, the spectral function, "
                                   "band gaps and a window of modes; write modes.h5, dos.csv, summary.json, mode-N.vtk");
  auto* disp = case_verb("dispersion", "the Bloch branches of the case's crystal along the [dispersion] q path, "
                                       "group velocities, closed forms; write dispersion.h5, dispersion.csv, "
                                       "figures/dispersion_bands.png, summary.json");
  bool no_modal = false;
  auto* cross = case_verb("crosscheck", "pulse and modes on the same packing, side by side: V_P, band edge and gaps "
                                        "measured vs predicted; integrator vs modal superposition");
  cross->add_flag("--no-modal", no_modal, "skip the modal superposition (it needs all modes: a dense diagonalisation)");
  bool with_modal = false;
  auto* runv = case_verb("run", "everything a case asks: packing (made or reused), modes, pulse, analyses, cross-check, "
                                "figures, report.md/report.html");
  runv->add_flag("--modal", with_modal, "also the modal superposition against the integrator (all modes: slow)");
  fs::path cases_dir = "cases/paper/runs", validation_doc = "docs/validation.md", validate_out = "out/validation";
  auto* validate = app.add_subcommand("validate", "run every case of cases/paper/runs and write docs/validation.md from "
                                                  "their reports (long: minutes per case)");
  validate->add_option("--cases", cases_dir, "directory of cases")->capture_default_str();
  validate->add_option("-o,--output", validate_out, "where the runs go")->capture_default_str();
  validate->add_option("--doc", validation_doc, "the generated page")->capture_default_str();
  fs::path dir;
  std::string case_override;
  auto* figures = app.add_subcommand("figures", "draw the PNG figures of a result directory (pulse: Figs. 2-4 analogues; "
                                                "modes: DOS, spectral function)");
  figures->add_option("DIR", dir, "output directory of a pulse, modes or crosscheck run")->required();
  auto* analyse = app.add_subcommand("analyse", "re-run the signal analyses on DIR/pulse.h5 without re-simulating");
  analyse->add_option("DIR", dir, "output directory of a pulse run")->required();
  analyse->add_option("--case", case_override, "take the [analysis] settings from this case instead of the stored one");

  auto* export_lmp = case_verb("export-lammps", "relax (or reuse) the packing and write a LAMMPS deck of the case's "
                                                "pulse: packing.data, in.pulse, handoff.json (docs/lammps.md)");
  auto* import_lmp = app.add_subcommand("import-lammps", "read the output of a LAMMPS run of an exported deck and write "
                                                         "DIR/pulse.h5 (source = lammps)");
  import_lmp->add_option("DIR", dir, "directory written by export-lammps, after the LAMMPS run")->required();

  for (CLI::App* v : app.get_subcommands([](CLI::App*) { return true; })) add_global_options(*v, threads, library_threads, quiet);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const bool no_verb = dynamic_cast<const CLI::RequiredError*>(&e) || dynamic_cast<const CLI::ExtrasError*>(&e);
    if (!speaks) return e.get_exit_code() == 0 ? 0 : 2;  // rank 0 says it
    if (no_verb && app.get_subcommands().empty()) return unknown_verb(app);
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (!*check) restart_for_large_case(case_path, argv);
  set_threads(threads);
  set_library_threads(library_threads);
  try {
    if (quiet) discard_standard_output();
#ifdef GRAINWAVE_MPI
    if (cli::mpi_rank() > 0 && !*modes) return 0;  // under mpirun only `modes` is distributed
#endif
    if (*check) return cmd_check(case_path);
    if (*pack) return cmd_pack(case_path, out, quiet);
    if (*pulse) return cmd_pulse(case_path, out, quiet);
    if (*modes) return cmd_modes(case_path, out, quiet);
    if (*disp) return cmd_dispersion(case_path, out, quiet);
    if (*cross) return cmd_crosscheck(case_path, out, quiet, !no_modal);
    if (*analyse) return cmd_analyse(dir, case_override);
    if (*figures) return cmd_figures(dir);
    if (*runv) return cmd_run(case_path, out, quiet, with_modal);
    if (*export_lmp) return cmd_export_lammps(case_path, out, quiet);
    if (*import_lmp) return cmd_import_lammps(dir);
    if (*validate) return cmd_validate(cases_dir, validate_out, validation_doc, quiet);
  } catch (const InputError& e) {
    if (speaks) std::fprintf(stderr, "grainwave: error: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    if (speaks) std::fprintf(stderr, "grainwave: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    if (speaks) std::fprintf(stderr, "grainwave: failed: %s\n", e.what());
    return 1;
  }
  return 0;
}
