// grainwave command-line tool.  Verbs: check, pack (more in later modules).
// Exit codes: 0 success, 1 numerical or I/O failure, 2 bad input or usage.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "grainwave/case.hpp"
#include "grainwave/lammps.hpp"
#include "grainwave/packing_io.hpp"
#include "grainwave/relax.hpp"
#include "grainwave/structure.hpp"
#include "grainwave/threads.hpp"
#include "grainwave/version.hpp"

namespace fs = std::filesystem;
using namespace grainwave;
using json = nlohmann::json;

namespace {

std::string command_line;

void write_json_atomically(const fs::path& path, const json& j) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << j.dump(2) << "\n";
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
}

/// The output directory must be creatable; created only after all input checks.
void prepare_output(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create output directory " + dir.string() + ": " + ec.message());
}

void print_case(const Case& c) {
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

struct PackResult {
  Packing packing;
  ContactList contacts;
  Structure structure;
  RelaxReport relax;
  json summary;
};

PackResult build_packing(const Case& c, std::uint64_t seed, bool progress) {
  PackResult r{make_packing(c, seed), ContactList(c.skin), {}, {}, {}};
  r.contacts.build(r.packing);
  RelaxOptions o = c.relax;
  o.progress = progress;
  r.relax = relax(r.packing, c.contact, r.contacts, o);
  if (!r.relax.converged)
    throw std::runtime_error("relaxation (" + r.relax.method + ") did not converge: max force " +
                             std::to_string(r.relax.max_force) + " N = " + std::to_string(r.relax.relative_residual) +
                             " of the mean contact force after " + std::to_string(r.relax.steps) +
                             " steps; raise [relax] max_steps or force_tolerance");
  r.structure = analyse_structure(r.packing, c.contact, r.contacts);
  const Structure& s = r.structure;
  json& j = r.summary;
  j["seed"] = seed;
  j["particles"] = r.packing.size();
  j["mobile_particles"] = r.packing.mobile_count();
  j["contacts"] = s.contacts;
  j["coordination"] = s.coordination;
  j["coordination_backbone"] = s.coordination_backbone;
  j["rattlers"] = s.rattlers;
  j["rattler_rule_min_contacts"] = s.min_contacts;
  j["mean_contact_force_N"] = s.mean_contact_force;
  j["max_force_N"] = s.max_force;
  j["relative_residual"] = s.mean_contact_force > 0 ? s.max_force / s.mean_contact_force : 0.0;
  j["relax"] = {{"method", r.relax.method}, {"steps", r.relax.steps},
                {"force_evaluations", r.relax.force_evaluations}, {"energy_J", r.relax.energy},
                {"wall_time_s", r.relax.seconds}};
  j["sigma_zz0_Pa"] = std::vector<double>(s.sigma_zz.begin() + 1, s.sigma_zz.end() - 1);
  j["sigma_zz0_layers"] = "mobile layers 1..nz (static virial, layer volume lx ly h, compression > 0)";
  return r;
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
    PackResult r = build_packing(c, seed, !quiet);
    const fs::path dir = ensemble ? out / ("seed-" + std::to_string(seed)) : out;
    prepare_output(dir);
    save_packing((dir / "packing.h5").string(), r.packing, r.contacts, packing_parameters(c, seed), seed);
    write_lammps_data((dir / "packing.data").string(), r.packing);
    coordination.push_back(r.structure.coordination);
    if (!quiet)
      std::printf("seed %llu: relaxed by %s in %ld steps, %.3f s; max force %.3e N (%.2e of mean %.4g N); C = %.4f, "
                  "rattlers %zu; sigma_zz0(layer 1) = %.2f Pa\n",
                  (unsigned long long)seed, r.relax.method.c_str(), r.relax.steps, r.relax.seconds,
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
  auto* pack = app.add_subcommand("pack", "build and relax the packing(s) of a case; write packing.h5, packing.data, summary.json");
  pack->add_option("CASE", case_path, "case file (TOML)")->required();
  pack->add_option("-o,--output", out, "output directory (created)")->required();
  pack->add_flag("-q,--quiet", quiet, "only the final line");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  set_library_threads(threads);
  try {
    if (*check) return cmd_check(case_path);
    if (*pack) return cmd_pack(case_path, out, quiet);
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
