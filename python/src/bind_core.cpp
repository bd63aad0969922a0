// core/ and the case file: FccSpec, ContactLaw, Packing, Case (run/case.hpp).
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "bindings.hpp"
#include "grainwave/core/packing.hpp"
#include "grainwave/run/case.hpp"
#include "grainwave/run/stages.hpp"

namespace grainwave::python {

namespace {

void bind_spec_and_law(py::module_& m) {
  py::class_<FccSpec>(m, "FccSpec", "FCC packing of square layers (docs/theory.md section 1).")
      .def(py::init<>())
      .def(py::init([](int nx, int ny, int nz, double radius, double density, double overlap) {
             return FccSpec{nx, ny, nz, radius, density, overlap};
           }),
           py::arg("nx") = 4, py::arg("ny") = 4, py::arg("nz") = 200, py::arg("radius") = 1e-3,
           py::arg("density") = 2000.0, py::arg("overlap") = 1e-6)
      .def_readwrite("nx", &FccSpec::nx, "particles per layer along x (>= 3)")
      .def_readwrite("ny", &FccSpec::ny, "particles per layer along y (>= 3)")
      .def_readwrite("nz", &FccSpec::nz, "mobile layers (>= 1), plus a fixed wall layer below and above")
      .def_readwrite("radius", &FccSpec::radius, "mean radius a0 [m]")
      .def_readwrite("density", &FccSpec::density, "particle density [kg/m^3]")
      .def_readwrite("overlap", &FccSpec::overlap, "contact overlap delta_bar of the crystal [m]")
      .def("__repr__", [](const FccSpec& s) {
        return "FccSpec(nx=" + std::to_string(s.nx) + ", ny=" + std::to_string(s.ny) + ", nz=" + std::to_string(s.nz) +
               ", radius=" + std::to_string(s.radius) + ", overlap=" + std::to_string(s.overlap) + ")";
      });

  py::class_<ContactLaw>(m, "ContactLaw", "Contact law (docs/theory.md section 2); SI units.")
      .def(py::init<>())
      .def_property(
          "normal", [](const ContactLaw& l) { return std::string(to_string(l.normal)); },
          [](ContactLaw& l, const std::string& s) { l.normal = normal_model_from_string(s); },
          "normal model: 'linear' or 'hertz'")
      .def_readwrite("k", &ContactLaw::k, "linear normal stiffness [N/m]")
      .def_readwrite("k_hertz", &ContactLaw::k_hertz, "Hertz constant k_H [N/m^(3/2)]")
      .def_readwrite("tangential", &ContactLaw::tangential, "tangential spring with Coulomb limit")
      .def_readwrite("k_t", &ContactLaw::k_t, "tangential stiffness [N/m]")
      .def_readwrite("mu", &ContactLaw::mu, "Coulomb friction coefficient")
      .def(
          "normal_response",
          [](const ContactLaw& l, double delta) {
            const NormalResponse r = l.normal_response(delta);
            return py::make_tuple(r.force, r.stiffness, r.energy);
          },
          py::arg("delta"), "(f_n [N], k_n [N/m], U [J]) at overlap delta [m]")
      .def("contact_duration", &ContactLaw::contact_duration, py::arg("mass"), py::arg("delta"),
           "tc = pi sqrt(m / (2 k_n)) [s] for two particles of mass m [kg] at overlap delta [m]")
      .def("validate", &ContactLaw::validate, "raise ValueError naming a bad parameter");
}

void bind_packing(py::module_& m) {
  py::class_<Box>(m, "Box", "Box periodic in x and y [m].")
      .def_readonly("lx", &Box::lx, "periodic length along x [m]")
      .def_readonly("ly", &Box::ly, "periodic length along y [m]");
  py::class_<Packing>(m, "Packing",
                      "Spheres in a box periodic in x, y between fixed wall layers. Positions are ref + u. "
                      "Array attributes are read-only views of the C++ arrays (no copy).")
      .def_readonly("box", &Packing::box)
      .def_readonly("nz", &Packing::nz, "mobile layers")
      .def_readonly("layer_spacing", &Packing::layer_spacing, "h = d / sqrt(2) [m]")
      .def_readonly("density", &Packing::density, "[kg/m^3]")
      .def("__len__", &Packing::size)
      .def_property_readonly("size", &Packing::size, "number of particles N")
      .def_property_readonly("mobile_count", &Packing::mobile_count, "particles that are not fixed")
      .def_property_readonly("ref", [](py::object self) { return view_vec3(self.cast<const Packing&>().ref, self); },
                             "reference positions [m], shape (N, 3)")
      .def_property_readonly("u", [](py::object self) { return view_vec3(self.cast<const Packing&>().u, self); },
                             "displacements from ref [m], shape (N, 3)")
      .def_property_readonly(
          "positions",
          [](const Packing& p) {
            std::vector<Vec3> r(p.size());
            for (std::size_t i = 0; i < p.size(); ++i) r[i] = p.position(i);
            return view_vec3(r, py::handle());  // no base: numpy copies
          },
          "ref + u [m], shape (N, 3) (a copy)")
      .def_property_readonly("radius", [](py::object self) { return view(self.cast<const Packing&>().radius, self); },
                             "radii [m], shape (N,)")
      .def_property_readonly("mass", [](py::object self) { return view(self.cast<const Packing&>().mass, self); },
                             "masses [kg], shape (N,)")
      .def_property_readonly("inertia",
                             [](py::object self) { return view(self.cast<const Packing&>().inertia, self); },
                             "moments of inertia 2/5 m a^2 [kg m^2], shape (N,)")
      .def_property_readonly("fixed", [](py::object self) { return view(self.cast<const Packing&>().fixed, self); },
                             "1 for wall particles, uint8, shape (N,)")
      .def_property_readonly("layer", [](py::object self) { return view(self.cast<const Packing&>().layer, self); },
                             "lattice layer: 0 bottom wall, 1..nz mobile, nz+1 top wall; int32, shape (N,)")
      .def("copy", [](const Packing& p) { return Packing(p); }, "an independent copy");
  m.def("make_fcc", &make_fcc, py::arg("spec"),
        "The FCC crystal of `spec` (layers 0 and nz+1 fixed), unrelaxed. ValueError on a bad spec.");
  m.def(
      "randomise_radii",
      [](const Packing& p, double da, std::uint64_t seed) {
        Packing q = p;
        randomise_radii(q, da, seed);
        return q;
      },
      py::arg("packing"), py::arg("da"), py::arg("seed"),
      "A copy with radii a0 + U(-da, da) [m] (mt19937_64 from `seed`, particle order) and masses updated.");
}

void bind_case(py::module_& m) {
  py::class_<PackingConfig>(m, "PackingConfig", "[packing] of a case")
      .def_readwrite("fcc", &PackingConfig::fcc)
      .def_readwrite("radius_spread", &PackingConfig::radius_spread, "Da [m]")
      .def_readwrite("seeds", &PackingConfig::seeds)
      .def_readwrite("lammps_data", &PackingConfig::lammps_data);
  py::class_<ModesConfig>(m, "ModesConfig", "[modes] of a case (docs/case-file.md)")
      .def_readwrite("spectrum", &ModesConfig::spectrum, "'kpm' or 'full'")
      .def_readwrite("solver", &ModesConfig::solver)
      .def_readwrite("nev", &ModesConfig::nev)
      .def_readwrite("target_hz", &ModesConfig::target_hz, "[Hz]")
      .def_readwrite("lowest", &ModesConfig::lowest)
      .def_readwrite("prestress", &ModesConfig::prestress)
      .def_readwrite("f_max_hz", &ModesConfig::f_max_hz, "[Hz]; 0: 1.02 x the frequency bound")
      .def_readwrite("bins", &ModesConfig::bins)
      .def_readwrite("kpm_moments", &ModesConfig::kpm_moments)
      .def_readwrite("kpm_vectors", &ModesConfig::kpm_vectors)
      .def_readwrite("gap_threshold", &ModesConfig::gap_threshold);
  py::class_<Case>(m, "Case",
                   "A validated case file (run/case.hpp). Sub-structures can be changed in place; parse_case "
                   "validates, attribute changes are not re-validated.")
      .def_readonly("path", &Case::path)
      .def_readonly("name", &Case::name)
      .def_readonly("description", &Case::description)
      .def_readonly("text", &Case::text, "the case file's text")
      .def_readwrite("packing", &Case::packing)
      .def_readwrite("contact", &Case::contact)
      .def_readwrite("modes", &Case::modes)
      .def_readwrite("skin", &Case::skin, "Verlet skin [m]")
      .def_property_readonly("duration", [](const Case& c) { return c.pulse.duration; }, "[pulse] duration [s]")
      .def_property_readonly("record_interval", [](const Case& c) { return c.pulse.record_interval; },
                             "[pulse] sampling interval [s]")
      .def_property_readonly("analysis_layer", [](const Case& c) { return c.analysis.layer; },
                             "[analysis] layer of the stress-time signal")
      .def("packing_parameters", &packing_parameters, py::arg("seed"),
           "canonical text of the keys that determine the relaxed packing of `seed`")
      .def("make_packing", &make_packing, py::arg("seed"),
           "the unrelaxed packing of `seed` (FCC with randomised radii, or the LAMMPS data file)");
  m.def("load_case", &load_case, py::arg("path"),
        "Read and validate a case file (TOML). InputError names file, line, key, value and what is allowed.");
  m.def("parse_case", &parse_case, py::arg("text"), py::arg("path") = "<string>",
        "Validate a case given as TOML text (`path` is used in messages only).");
}

}  // namespace

void bind_core(py::module_& m) {
  bind_spec_and_law(m);
  bind_packing(m);
  bind_case(m);
}

}  // namespace grainwave::python
