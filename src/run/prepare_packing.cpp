// The packing stage: made once per parameter set, then reused from DIR/packing.h5.
#include <cstdio>
#include <stdexcept>

#include "grainwave/io/atomic_file.hpp"
#include "grainwave/io/lammps.hpp"
#include "grainwave/contact/network.hpp"
#include "grainwave/io/packing_file.hpp"
#include "grainwave/io/vtk.hpp"
#include "grainwave/run/stages.hpp"

namespace fs = std::filesystem;

namespace grainwave {

void write_json_atomically(const fs::path& path, const nlohmann::json& j) {
  write_text_atomically(path, j.dump(2) + "\n");
}

namespace {

PackingSummary structure_summary(const Packing& p, const Structure& s) {
  PackingSummary j;
  j.particles = p.size();
  j.mobile_particles = p.mobile_count();
  j.contacts = s.contacts;
  j.coordination = s.coordination;
  j.coordination_backbone = s.coordination_backbone;
  j.rattlers = s.rattlers;
  j.rattler_rule_min_contacts = s.min_contacts;
  j.mean_contact_force_N = s.mean_contact_force;
  j.max_force_N = s.max_force;
  j.relative_residual = s.mean_contact_force > 0 ? s.max_force / s.mean_contact_force : 0.0;
  j.sigma_zz0_Pa = std::vector<double>(s.sigma_zz.begin() + 1, s.sigma_zz.end() - 1);
  return j;
}

}  // namespace

Packing make_packing(const Case& c, std::uint64_t seed) {
  if (!c.packing.lammps_data.empty()) return read_lammps_data(c.packing.lammps_data, c.packing.fcc);
  Packing p = make_fcc(c.packing.fcc);
  if (c.packing.radius_spread > 0) randomise_radii(p, c.packing.radius_spread, seed);
  return p;
}

PreparedPacking prepare_packing(const Case& c, std::uint64_t seed, const fs::path& dir, bool progress) {
  PreparedPacking r{make_packing(c, seed), ContactList(c.skin), {}, {}, false, {}};
  const fs::path file = dir / "packing.h5";
  const std::string params = packing_parameters(c, seed);
  if (fs::exists(file)) {
    std::string stored;
    try {
      stored = read_packing_parameters(file.string());
    } catch (const std::exception&) {
      // not a packing file of this tool (unreadable, no parameters): rebuild below
    }
    if (stored == params) {
      // The packing of these parameters: reused, so it must pass every check
      // (load_packing refuses a damaged file with InputError, before any work).
      SavedPacking saved = load_packing(file.string(), c.skin);
      r.packing = std::move(saved.packing);
      r.contacts = std::move(saved.contacts);
      r.reused = true;
    }
  }
  if (!r.reused) {
    r.contacts.build(r.packing);
    RelaxOptions o = c.relax;
    o.progress = progress;
    r.relax = relax(r.packing, c.contact, r.contacts, o);
    if (!r.relax.converged)
      throw std::runtime_error("relaxation (" + r.relax.method + ") did not converge: " +
                               r.relax.diagnosis(o.force_tolerance, o.max_steps));
    if (c.relax.method == RelaxMethod::none && r.relax.relative_residual > o.force_tolerance)
      std::fprintf(stderr,
                   "note: [relax] method = \"none\": the packing is taken as it is, max force %.2e of the mean "
                   "contact force (force_tolerance %.2e); \"auto\" relaxes it\n",
                   r.relax.relative_residual, o.force_tolerance);
    fs::create_directories(dir);
    const ContactNetwork network = contact_network(r.packing, c.contact, r.contacts);
    save_packing(file.string(), r.packing, r.contacts, params, seed, &network);
    write_contacts_vtp(dir / "contacts.vtp", r.packing, network);
    write_lammps_data((dir / "packing.data").string(), r.packing);
  }
  r.structure = analyse_structure(r.packing, c.contact, r.contacts);
  r.summary = structure_summary(r.packing, r.structure);
  r.summary.seed = seed;
  r.summary.reused_packing = r.reused;
  if (!r.reused)
    r.summary.relax = RelaxSummary{r.relax.method, r.relax.steps, r.relax.force_evaluations, r.relax.energy,
                                   r.relax.seconds};
  return r;
}

}  // namespace grainwave
