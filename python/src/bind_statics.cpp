// contact/list.hpp and statics/: the contact list, the relaxation, the
// structure, and the prepared packing of a case (run/stages.hpp).
#include <pybind11/stl.h>

#include <stdexcept>

#include "arrays.hpp"
#include "bindings.hpp"
#include "grainwave/run/stages.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"

namespace grainwave::python {

namespace {

/// The packing of one seed as prepare_packing makes it (make_packing, a
/// contact list with the case's skin, relax with the case's [relax]
/// options, analyse_structure), in memory: nothing is written.
PreparedPacking prepare_in_memory(const Case& c, std::uint64_t seed) {
  PreparedPacking r{make_packing(c, seed), ContactList(c.skin), {}, {}, false, {}};
  r.contacts.build(r.packing);
  RelaxOptions o = c.relax;
  o.progress = false;
  r.relax = relax(r.packing, c.contact, r.contacts, o);
  if (!r.relax.converged)
    throw std::runtime_error("relaxation (" + r.relax.method + ") did not converge: max force " +
                             std::to_string(r.relax.max_force) + " N = " + std::to_string(r.relax.relative_residual) +
                             " of the mean contact force after " + std::to_string(r.relax.steps) +
                             " steps; raise [relax] max_steps or force_tolerance");
  r.structure = analyse_structure(r.packing, c.contact, r.contacts);
  return r;
}

void bind_contacts(py::module_& m) {
  py::class_<ContactList>(m, "ContactList", "Candidate contact pairs (Verlet list with skin) and their springs.")
      .def(py::init<double>(), py::arg("skin") = 0.0, "skin [m] >= 0")
      .def("build", &ContactList::build, py::arg("packing"), "rebuild from scratch (cell list)")
      .def_property_readonly("skin", &ContactList::skin, "[m]")
      .def("__len__", &ContactList::size)
      .def_property_readonly(
          "pairs",
          [](py::object self) {
            const auto& c = self.cast<const ContactList&>();
            static_assert(sizeof(Pair) == 2 * sizeof(std::uint32_t));
            return view(c.pairs.empty() ? nullptr : &c.pairs.front().i, {py::ssize_t(c.size()), 2}, self);
          },
          "particle indices (i, j), i < j, uint32, shape (M, 2)")
      .def_property_readonly("xi", [](py::object self) { return view_vec3(self.cast<const ContactList&>().xi, self); },
                             "tangential spring of each pair [m], shape (M, 3)")
      .def_property_readonly("touching",
                             [](py::object self) { return view(self.cast<const ContactList&>().touching, self); },
                             "1 where the pair touched at the last force evaluation, uint8, shape (M,)");
}

void bind_relax(py::module_& m) {
  py::class_<RelaxReport>(m, "RelaxReport", "What the relaxation did.")
      .def_readonly("method", &RelaxReport::method, "'newton', 'fire', 'newton+fire' or 'none'")
      .def_readonly("converged", &RelaxReport::converged)
      .def_readonly("steps", &RelaxReport::steps)
      .def_readonly("force_evaluations", &RelaxReport::force_evaluations)
      .def_readonly("max_force", &RelaxReport::max_force, "[N]")
      .def_readonly("mean_contact_force", &RelaxReport::mean_contact_force, "[N]")
      .def_readonly("relative_residual", &RelaxReport::relative_residual, "max_force / mean_contact_force")
      .def_readonly("energy", &RelaxReport::energy, "[J]")
      .def_readonly("seconds", &RelaxReport::seconds, "wall time [s]");
  m.def(
      "relax",
      [](Packing& p, const ContactLaw& law, ContactList& contacts, const std::string& method, double force_tolerance,
         long max_steps) {
        RelaxOptions o;
        o.method = relax_method_from_string(method);
        o.force_tolerance = force_tolerance;
        o.max_steps = max_steps;
        py::gil_scoped_release release;
        return relax(p, law, contacts, o);
      },
      py::arg("packing"), py::arg("law"), py::arg("contacts"), py::arg("method") = "auto",
      py::arg("force_tolerance") = 1e-10, py::arg("max_steps") = 2'000'000,
      "Relax `packing` in place at fixed volume (Newton if frictionless, else FIRE; method 'auto', 'newton', "
      "'fire', or 'none': its forces only); `contacts` must be built on it. Returns RelaxReport (check .converged). Releases the GIL.");

  py::class_<Structure>(m, "Structure", "Contacts, coordination, rattlers and static layer stress.")
      .def_property_readonly("contacts_per_particle",
                             [](py::object self) { return view(self.cast<const Structure&>().contacts_per_particle, self); },
                             "int32, shape (N,)")
      .def_property_readonly("rattler", [](py::object self) { return view(self.cast<const Structure&>().rattler, self); },
                             "1 for rattlers, uint8, shape (N,)")
      .def_readonly("rattlers", &Structure::rattlers)
      .def_readonly("contacts", &Structure::contacts, "touching pairs, wall contacts included")
      .def_readonly("min_contacts", &Structure::min_contacts)
      .def_readonly("coordination", &Structure::coordination, "mean contacts per mobile particle")
      .def_readonly("coordination_backbone", &Structure::coordination_backbone)
      .def_readonly("mean_contact_force", &Structure::mean_contact_force, "[N]")
      .def_readonly("max_force", &Structure::max_force, "[N]")
      .def_property_readonly("sigma_zz", [](py::object self) { return view(self.cast<const Structure&>().sigma_zz, self); },
                             "static virial stress per layer l = 0..nz+1 [Pa], shape (nz + 2,)")
      .def_property_readonly("sigma_xz", [](py::object self) { return view(self.cast<const Structure&>().sigma_xz, self); },
                             "[Pa], shape (nz + 2,)");
  m.def("analyse_structure", &analyse_structure, py::arg("packing"), py::arg("law"), py::arg("contacts"),
        py::arg("min_contacts") = -1, "Structure of the packing as it is (-1: the law's default rattler rule).");
}

void bind_prepared(py::module_& m) {
  py::class_<PreparedPacking>(m, "PreparedPacking",
                              "A relaxed packing of a case: packing, contacts (with springs), structure, relaxation.")
      .def_readonly("packing", &PreparedPacking::packing)
      .def_readonly("contacts", &PreparedPacking::contacts)
      .def_readonly("structure", &PreparedPacking::structure)
      .def_readonly("relax_report", &PreparedPacking::relax, "empty when reused")
      .def_readonly("reused", &PreparedPacking::reused, "read from DIR/packing.h5 (same parameters)");
  m.def(
      "prepare_packing",
      [](const Case& c, std::optional<std::uint64_t> seed, std::optional<std::string> directory) {
        const std::uint64_t s = seed ? *seed : c.packing.seeds.front();
        py::gil_scoped_release release;
        if (directory) return prepare_packing(c, s, *directory, false);
        return prepare_in_memory(c, s);
      },
      py::arg("case"), py::arg("seed") = py::none(), py::arg("directory") = py::none(),
      "The relaxed packing of `seed` (default: the case's first). With `directory`: exactly the command line's "
      "packing stage (reuses DIR/packing.h5 made with the same parameters, else relaxes and writes packing.h5 "
      "and packing.data); without: the same steps in memory, nothing written. RuntimeError when the relaxation "
      "does not converge. Releases the GIL.");
}

}  // namespace

void bind_statics(py::module_& m) {
  bind_contacts(m);
  bind_relax(m);
  bind_prepared(m);
}

}  // namespace grainwave::python
