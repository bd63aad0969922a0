// grainwave command-line tool.  Verbs: check, pack (more in later modules).
// Exit codes: 0 success, 1 numerical or I/O failure, 2 bad input or usage.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <algorithm>
#include <nlohmann/json.hpp>

#include "grainwave/run/case.hpp"
#include "grainwave/io/lammps.hpp"
#include "grainwave/io/packing_file.hpp"
#include "grainwave/run/stages.hpp"
#include "grainwave/io/h5.hpp"
#include "grainwave/run/figures.hpp"
#include "grainwave/run/report.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"
#include "grainwave/util/threads.hpp"
#include "grainwave/version.hpp"

namespace fs = std::filesystem;
using namespace grainwave;
using json = nlohmann::json;

namespace {

std::string command_line;

/// The output directory must be creatable; created only after all input checks.
void prepare_output(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create output directory " + dir.string() + ": " + ec.message());
}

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
}

int cmd_check(const std::string& case_path) {
  Case c = load_case(case_path);
  print_case(c);
  // Build (not relax) the packing: catches problems of the geometry too.
  Packing p = make_packing(c, c.packing.seeds.front());
  std::printf("  %zu particles (%zu mobile); case is valid\n", p.size(), p.mobile_count());
  return 0;
}

int cmd_pack(const std::string& case_path, const fs::path& out, bool quiet) {
  const auto t0 = std::chrono::steady_clock::now();
  Case c = load_case(case_path);
  if (!quiet) print_case(c);
  prepare_output(out);
  json top;
  top["grainwave_version"] = version;
  top["command"] = command_line;
  top["case"] = fs::absolute(c.path).string();
  top["name"] = c.name;
  const bool ensemble = c.packing.seeds.size() > 1;
  std::vector<double> coordination;
  for (auto seed : c.packing.seeds) {
    const fs::path dir = ensemble ? out / ("seed-" + std::to_string(seed)) : out;
    PreparedPacking r = prepare_packing(c, seed, dir, !quiet);
    coordination.push_back(r.structure.coordination);
    if (!quiet)
      std::printf("seed %llu: %s; max force %.3e N (%.2e of mean %.4g N); C = %.4f, rattlers %zu; "
                  "sigma_zz0(layer 1) = %.2f Pa\n",
                  (unsigned long long)seed,
                  r.reused ? "reused packing.h5 (same parameters)"
                           : ("relaxed by " + r.relax.method + " in " + std::to_string(r.relax.steps) + " steps, " +
                              std::to_string(r.relax.seconds) + " s").c_str(),
                  r.structure.max_force, r.structure.max_force / r.structure.mean_contact_force,
                  r.structure.mean_contact_force, r.structure.coordination, r.structure.rattlers,
                  r.structure.sigma_zz[1]);
    if (ensemble) {
      r.summary["directory"] = dir.filename().string();
      write_json_atomically(dir / "summary.json", r.summary);
      top["realisations"].push_back(r.summary);
    } else {
      top.update(r.summary);
    }
  }
  if (ensemble) {
    double mean = 0, var = 0;
    for (double z : coordination) mean += z;
    mean /= coordination.size();
    for (double z : coordination) var += (z - mean) * (z - mean);
    const double sd = coordination.size() > 1 ? std::sqrt(var / (coordination.size() - 1)) : 0.0;
    top["ensemble"] = {{"seeds", c.packing.seeds}, {"coordination_mean", mean}, {"coordination_sd", sd}};
    std::printf("ensemble of %zu: C = %.4f +- %.4f (sample sd)\n", coordination.size(), mean, sd);
  }
  top["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_json_atomically(out / "summary.json", top);
  std::printf("wrote %s\n", (out / "summary.json").string().c_str());
  return 0;
}

json run_header(const Case& c) {
  json top;
  top["grainwave_version"] = version;
  top["command"] = command_line;
  top["case"] = fs::absolute(c.path).string();
  top["name"] = c.name;
  return top;
}

/// A case for the verbs that analyse one realisation.
Case load_single_case(const std::string& case_path, const std::string& verb) {
  Case c = load_case(case_path);
  if (c.packing.seeds.size() != 1)
    throw CaseError(c.path + ": [packing] seeds: the " + verb + " verb works on one realisation; give a single seed");
  return c;
}

/// Common start and end of a single-realisation run: output directory,
/// header, packing (made or reused); then wall time and summary.json.
struct Run {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  json top;
  PreparedPacking prep;
};

Run begin_run(const Case& c, const fs::path& out, bool quiet, bool header = true) {
  if (!quiet && header) print_case(c);
  prepare_output(out);
  Run r;
  r.top = run_header(c);
  r.prep = prepare_packing(c, c.packing.seeds.front(), out, !quiet);
  r.top["packing"] = r.prep.summary;
  return r;
}

void end_run(Run& r, const fs::path& out) {
  r.top["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - r.t0).count();
  write_json_atomically(out / "summary.json", r.top);
}

int cmd_pulse(const std::string& case_path, const fs::path& out, bool quiet) {
  const Case c = load_single_case(case_path, "pulse");
  Run run = begin_run(c, out, quiet);
  json& top = run.top;
  top["pulse"] = run_pulse_stage(c, run.prep, out, !quiet);
  end_run(run, out);
  const json& a = top["pulse"]["analysis"];
  std::printf("pulse: %ld steps of %.3g s, %lld clapping contacts, energy error %.2e; highest frequency %.2f kHz, "
              "V (%.0f-%.0f kHz slope) = %.1f m/s, sine fit f0 = %.2f kHz, V = w0 h/2 = %.1f m/s\n",
              top["pulse"]["steps"].get<long>(), top["pulse"]["dt_s"].get<double>(),
              top["pulse"]["clapping_contacts"].get<long long>(), top["pulse"]["max_energy_error"].get<double>(),
              a["highest_frequency_hz"].get<double>() / 1e3, c.analysis.speed_f_min / 1e3, c.analysis.speed_f_max / 1e3,
              a["wave_speed_m_s"].get<double>(), a["sine_fit"]["f0_hz"].get<double>() / 1e3,
              a["sine_fit"]["speed_m_s"].get<double>());
  std::printf("wrote %s (pulse.h5, analysis.h5)\n", (out / "summary.json").string().c_str());
  return 0;
}

int cmd_modes(const std::string& case_path, const fs::path& out, bool quiet) {
  const Case c = load_single_case(case_path, "modes");
  Run run = begin_run(c, out, quiet);
  json& top = run.top;
  top["modes"] = run_modes_stage(c, run.prep, out, !quiet);
  end_run(run, out);
  const json& m = top["modes"];
  std::printf("modes: %zu DOFs (%zu rattlers excluded); P: band edge %.2f kHz, V = %.1f m/s; S: band edge %.2f kHz, "
              "V = %.1f m/s\n",
              m["dofs"].get<std::size_t>(), m["rattlers_excluded"].get<std::size_t>(),
              m["P"]["band_edge_khz"].get<double>(), m["P"]["wave_speed_m_s"].get<double>(),
              m["S"]["band_edge_khz"].get<double>(), m["S"]["wave_speed_m_s"].get<double>());
  std::printf("wrote %s (modes.h5, dos.csv)\n", (out / "summary.json").string().c_str());
  return 0;
}

int cmd_crosscheck(const std::string& case_path, const fs::path& out, bool quiet, bool modal) {
  const Case c = load_single_case(case_path, "crosscheck");
  if (modal && c.contact.tangential)
    throw CaseError(c.path + ": [contact] tangential = true: the modal superposition is frictionless only; use --no-modal");
  if (modal && c.pulse.source.kind != SourceKind::velocity_pulse)
    throw CaseError(c.path + ": [pulse] source: the modal superposition needs the velocity pulse; use --no-modal");
  Run run = begin_run(c, out, quiet);
  json& top = run.top;
  top["pulse"] = run_pulse_stage(c, run.prep, out, !quiet);
  top["modes"] = run_modes_stage(c, run.prep, out, !quiet);
  top["crosscheck"] = run_crosscheck_stage(c, run.prep, top["pulse"], top["modes"], out, modal, !quiet);
  end_run(run, out);
  std::printf("%-58s %12s %12s %10s\n", "quantity", "pulse", "modes", "rel. diff");
  for (const auto& r : top["crosscheck"]["table"])
    std::printf("%-58s %12.4g %12.4g %10.2e  [%s]\n", r["quantity"].get<std::string>().c_str(), r["pulse"].get<double>(),
                r["modes"].get<double>(), r["relative_difference"].get<double>(), r["unit"].get<std::string>().c_str());
  if (top["crosscheck"].contains("modal")) {
    const json& m = top["crosscheck"]["modal"];
    std::printf("modal superposition vs integrator, %s of layer %d: relative L2 difference %.3e (max over layers %.3e), "
                "%lld clapping contacts\n",
                m["quantity"].get<std::string>().c_str(), m["layer"].get<int>(),
                m["relative_l2_difference_layer"].get<double>(), m["relative_l2_difference_max"].get<double>(),
                m["clapping_contacts"].get<long long>());
  }
  std::printf("wrote %s\n", (out / "summary.json").string().c_str());
  return 0;
}

/// Every stage of one realisation into `out`; returns its summary (also in
/// out/summary.json).
json run_realisation(const Case& c, const fs::path& out, bool quiet, bool modal, bool header = true) {
  auto stage = [&](const char* what) {
    if (!quiet) std::fprintf(stderr, "== %s\n", what);
  };
  stage("packing");
  Run run = begin_run(c, out, quiet, header);
  json& top = run.top;
  stage("modes");
  top["modes"] = run_modes_stage(c, run.prep, out, !quiet);
  stage("pulse");
  top["pulse"] = run_pulse_stage(c, run.prep, out, !quiet);
  stage("cross-check");
  top["crosscheck"] = run_crosscheck_stage(c, run.prep, top["pulse"], top["modes"], out, modal, !quiet);
  stage("figures");
  const auto figures = write_figures(out, c.name);
  stage("report");
  top["report"] = write_report(c, top, out, figures);
  end_run(run, out);
  return top;
}

/// Every realisation into out/seed-N, then the ensemble: coherent average of
/// the signals and its analysis, averaged spectral functions, figures of the
/// averages, and the report with mean and spread.
json run_ensemble(const Case& c, const fs::path& out, bool quiet, bool modal) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!quiet) print_case(c);
  prepare_output(out);
  const std::size_t n = c.packing.seeds.size();
  std::vector<json> realisations;
  std::vector<PulseResult> pulses;
  std::vector<fs::path> modes_files;
  std::vector<double> coordination;
  for (std::size_t i = 0; i < n; ++i) {
    Case ci = c;
    ci.packing.seeds = {c.packing.seeds[i]};
    const fs::path dir = out / ("seed-" + std::to_string(ci.packing.seeds.front()));
    std::fprintf(stderr, "== realisation %zu of %zu (seed %llu) -> %s\n", i + 1, n,
                 (unsigned long long)ci.packing.seeds.front(), dir.string().c_str());
    json r = run_realisation(ci, dir, quiet, modal, false);
    r["directory"] = dir.filename().string();
    coordination.push_back(r["packing"]["coordination"].get<double>());
    pulses.push_back(read_pulse_h5((dir / "pulse.h5").string()));
    modes_files.push_back(dir / "modes.h5");
    realisations.push_back(std::move(r));
  }
  if (!quiet) std::fprintf(stderr, "== ensemble of %zu: averages, figures, report\n", n);
  json top = run_header(c);
  double mean_c = 0;
  for (double z : coordination) mean_c += z / double(n);
  top["packing"] = {{"coordination", mean_c}, {"note", "mean over the realisations"}};
  const PulseResult average = average_pulses(pulses);
  pulses.clear();
  write_pulse_h5((out / "pulse.h5").string(), average,
                 {{"grainwave_version", version}, {"case", c.text}, {"case_path", c.path},
                  {"ensemble", average.message}});
  top["pulse"] = {{"coherent_average_of", n}, {"analysis", analyse_pulse(c, average, out)}};
  top["modes"] = average_modes(c, modes_files, out);
  const auto figures = write_figures(out, c.name + " (ensemble average of " + std::to_string(n) + ")");
  top["report"] = write_ensemble_report(c, top, realisations, out, figures);
  top["realisations"] = realisations;
  top["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_json_atomically(out / "summary.json", top);
  return top;
}

int cmd_run(const std::string& case_path, const fs::path& out, bool quiet, bool modal) {
  const Case c = load_case(case_path);
  if (modal && (c.contact.tangential || c.pulse.source.kind != SourceKind::velocity_pulse))
    throw CaseError(c.path + ": --modal needs frictionless contacts and the velocity pulse");
  if (c.packing.seeds.size() > 1) run_ensemble(c, out, quiet, modal);
  else run_realisation(c, out, quiet, modal);
  std::printf("%s: report %s (and report.html), figures in %s, data in summary.json\n", c.name.c_str(),
              (out / "report.md").string().c_str(), (out / "figures").string().c_str());
  return 0;
}

int cmd_validate(const fs::path& cases_dir, const fs::path& out, const fs::path& doc) {
  if (!fs::is_directory(cases_dir)) throw CaseError(cases_dir.string() + ": no such directory of cases");
  std::vector<fs::path> cases;
  for (auto& e : fs::directory_iterator(cases_dir))
    if (e.path().extension() == ".toml") cases.push_back(e.path());
  std::sort(cases.begin(), cases.end());
  if (cases.empty()) throw CaseError(cases_dir.string() + ": no .toml cases");
  for (auto& p : cases) load_case(p.string());  // every case valid before any work
  std::ostringstream md;
  md << "# Validation against the paper\n\nGenerated by `" << command_line << "` (grainwave " << version
     << "); every number below is in the run's report.md and summary.json under " << out.string()
     << "/NAME. Do not edit by hand: re-run the command.\n\n";
  int agree = 0, differ = 0;
  for (const auto& p : cases) {
    const Case c = load_case(p.string());
    std::fprintf(stderr, "validate: %s\n", c.name.c_str());
    const fs::path dir = out / c.name;
    cmd_run(p.string(), dir, true, false);
    std::ifstream in(dir / "summary.json");
    const json s = json::parse(in);
    md << "## " << c.name << "\n\n" << c.description << "\n\n`grainwave run " << p.string() << " -o " << dir.string()
       << "`\n\n| quantity | paper | pulse | modes | verdict |\n| --- | --- | --- | --- | --- |\n";
    for (const auto& r : s["report"]) {
      auto cell = [&r](const char* key) {
        const json& v = r[key];
        if (v.is_null()) return std::string("-");
        char b[64];
        const std::string sd = std::string(key) + "_sd";
        if (r.contains(sd) && r[sd].is_number())
          std::snprintf(b, sizeof b, "%.4g ± %.2g", v.get<double>(), r[sd].get<double>());
        else
          std::snprintf(b, sizeof b, "%.4g", v.get<double>());
        return std::string(b);
      };
      const std::string verdict = r["verdict"].get<std::string>();
      agree += verdict.rfind("agrees", 0) == 0;
      differ += verdict.rfind("differs", 0) == 0;
      md << "| " << r["quantity"].get<std::string>() << (r["unit"].get<std::string>().empty() ? "" : " [" + r["unit"].get<std::string>() + "]")
         << " | " << cell("paper") << " | " << cell("pulse") << " | " << cell("modes") << " | " << verdict << " |\n";
    }
    md << "\n";
  }
  md << "Summary: " << agree << " comparisons agree with the paper within their tolerance, " << differ
     << " differ. Ensemble cases (several seeds) show the mean ± sample standard deviation over the "
        "realisations and are judged on the mean. Why the others differ, with the measurements behind "
        "each explanation: docs/results.md, section \"Differences from the paper\"; the coordination "
        "numbers of the 5-seed packings: docs/packings.md.\n";
  const fs::path tmp = doc.string() + ".tmp";
  {
    std::ofstream o(tmp);
    o << md.str();
  }
  fs::rename(tmp, doc);
  std::printf("validate: %zu cases, %d agree, %d differ; wrote %s\n", cases.size(), agree, differ, doc.string().c_str());
  return 0;
}

int cmd_figures(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw CaseError(dir.string() + ": not a directory of results");
  std::string title = dir.filename().string();
  if (fs::exists(dir / "summary.json")) {
    std::ifstream in(dir / "summary.json");
    const json j = json::parse(in, nullptr, false);
    if (!j.is_discarded() && j.contains("name")) title = j["name"].get<std::string>();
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
    H5File f = H5File::open(pulse.string());
    c = parse_case(f.read_string_attribute("case"), f.read_string_attribute("case_path") + " (stored in pulse.h5)");
  }
  const PulseResult r = read_pulse_h5(pulse.string());
  json analysis = analyse_pulse(c, r, dir);
  json top;
  if (fs::exists(dir / "summary.json")) {
    std::ifstream in(dir / "summary.json");
    top = json::parse(in, nullptr, false);
    if (top.is_discarded()) top = json::object();
  }
  top["pulse"]["analysis"] = analysis;
  top["analyse_command"] = command_line;
  write_json_atomically(dir / "summary.json", top);
  std::printf("analysis: highest frequency %.2f kHz, V = %.1f m/s (%s window, %s transform); wrote %s\n",
              analysis["highest_frequency_hz"].get<double>() / 1e3, analysis["wave_speed_m_s"].get<double>(),
              analysis["window"].get<std::string>().c_str(), analysis["space_transform"].get<std::string>().c_str(),
              (dir / "analysis.h5").string().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 0; i < argc; ++i) command_line += (i ? " " : "") + std::string(argv[i]);
  CLI::App app{"grainwave " + std::string(version) +
               ": lattice dynamics and sound waves in granular packings (SI units throughout)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(version));
  int threads = 1;
  app.add_option("--threads", threads, "threads for the numerical libraries (BLAS, CHOLMOD)")->check(CLI::PositiveNumber);

  std::string case_path;
  fs::path out;
  bool quiet = false;
  auto* check = app.add_subcommand("check", "validate a case file and print what it asks for");
  check->add_option("CASE", case_path, "case file (TOML)")->required();
  // Verbs that read a case and write an output directory.
  auto case_verb = [&](const char* name, const char* help) {
    auto* v = app.add_subcommand(name, help);
    v->add_option("CASE", case_path, "case file (TOML)")->required();
    v->add_option("-o,--output", out, "output directory (created)")->required();
    v->add_flag("-q,--quiet", quiet, "only the final lines");
    return v;
  };
  auto* pack = case_verb("pack", "build and relax the packing(s) of a case; write packing.h5, packing.data, summary.json");
  auto* pulse = case_verb("pulse", "relax (or reuse) the packing, run the DEM pulse, record every layer, analyse; "
                                   "write pulse.h5, analysis.h5, summary.json");
  auto* modes = case_verb("modes", "relax (or reuse) the packing, build K and M, compute the DOS, the spectral function, "
                                   "band gaps and a window of modes; write modes.h5, dos.csv, summary.json, mode-N.vtk");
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

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  set_library_threads(threads);
  try {
    if (*check) return cmd_check(case_path);
    if (*pack) return cmd_pack(case_path, out, quiet);
    if (*pulse) return cmd_pulse(case_path, out, quiet);
    if (*modes) return cmd_modes(case_path, out, quiet);
    if (*cross) return cmd_crosscheck(case_path, out, quiet, !no_modal);
    if (*analyse) return cmd_analyse(dir, case_override);
    if (*figures) return cmd_figures(dir);
    if (*runv) return cmd_run(case_path, out, quiet, with_modal);
    if (*validate) return cmd_validate(cases_dir, validate_out, validation_doc);
  } catch (const CaseError& e) {
    std::fprintf(stderr, "grainwave: error: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "grainwave: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "grainwave: failed: %s\n", e.what());
    return 1;
  }
  return 0;
}
