// io/: the readers of every result file (packing.h5, pulse.h5, modes.h5,
// analysis.h5), each checking what it reads (InputError naming the file).
#include <pybind11/stl.h>

#include <optional>

#include "arrays.hpp"
#include "bindings.hpp"
#include "grainwave/io/analysis_file.hpp"
#include "grainwave/io/modes_file.hpp"
#include "grainwave/io/packing_file.hpp"
#include "grainwave/io/pulse_file.hpp"

namespace grainwave::python {

namespace {

/// Everything the readers of io/modes_file.hpp give of one modes.h5.
struct ModesFile {
  ModesSpectra spectra;
  std::optional<ModesDominance> dominance_P, dominance_S;
  std::optional<ModeList> modes;
  bool full = false;
  std::optional<ModesWindow> window;
};

ModesFile read_modes(const std::string& path) {
  ModesFile f;
  f.spectra = read_modes_spectra(path);
  f.dominance_P = read_modes_dominance(path, Polarisation::P);
  f.dominance_S = read_modes_dominance(path, Polarisation::S);
  f.modes = read_mode_list(path, &f.full);
  f.window = read_modes_window(path);
  return f;
}

void bind_modes_file(py::module_& m) {
  py::class_<ModesSpectra>(m, "ModesSpectra", "The grid and densities of modes.h5 (views).")
      .def_property_readonly("k", [](py::object s) { return view(s.cast<const ModesSpectra&>().k, s); }, "spectral/k [rad/m], shape (nk,)")
      .def_property_readonly("frequency", [](py::object s) { return view(s.cast<const ModesSpectra&>().frequency, s); }, "bin centres [Hz], shape (nb,)")
      .def_property_readonly("dos", [](py::object s) { return view(s.cast<const ModesSpectra&>().dos, s); }, "DOS [1/Hz], shape (nb,)")
      .def_property_readonly("S_P", [](py::object s) {
        const auto& x = s.cast<const ModesSpectra&>();
        return view(x.S_P, s, {py::ssize_t(x.k.size()), py::ssize_t(x.frequency.size())});
      }, "S(k, f) of P [1/Hz], shape (nk, nb)")
      .def_property_readonly("S_S", [](py::object s) {
        const auto& x = s.cast<const ModesSpectra&>();
        return view(x.S_S, s, {py::ssize_t(x.k.size()), py::ssize_t(x.frequency.size())});
      }, "S(k, f) of S [1/Hz], shape (nk, nb)");
  py::class_<ModesDominance>(m, "ModesDominance", "Plane-wave dominance of one polarisation.")
      .def_property_readonly("dominance", [](py::object s) { return view(s.cast<const ModesDominance&>().dominance, s); }, "shape (nb,)")
      .def_readonly("threshold", &ModesDominance::threshold);
  py::class_<ModeList>(m, "ModeList", "Computed modes: the full spectrum's, else the window's.")
      .def_property_readonly("frequency", [](py::object s) { return view(s.cast<const ModeList&>().frequency, s); }, "[Hz], shape (nmodes,)")
      .def_property_readonly("participation_ratio", [](py::object s) { return view(s.cast<const ModeList&>().participation_ratio, s); }, "shape (nmodes,)");
  py::class_<ModesWindow>(m, "ModesWindowFile", "window/* of modes.h5 (views).")
      .def_property_readonly("frequency", [](py::object s) { return view(s.cast<const ModesWindow&>().frequency, s); }, "[Hz], shape (W,)")
      .def_property_readonly("residual", [](py::object s) { return view(s.cast<const ModesWindow&>().residual, s); }, "shape (W,)")
      .def_property_readonly("participation_ratio", [](py::object s) { return view(s.cast<const ModesWindow&>().participation_ratio, s); }, "shape (W,)")
      .def_property_readonly("layer_amplitude", [](py::object s) {
        const auto& w = s.cast<const ModesWindow&>();
        return view(w.layer_amplitude, s, {py::ssize_t(w.layers), py::ssize_t(w.frequency.size())});
      }, "M-norm share per mobile layer, shape (nz, W)")
      .def_property_readonly("vectors", [](py::object s) {
        const auto& w = s.cast<const ModesWindow&>();
        return view(w.vectors, s, {py::ssize_t(w.dofs), py::ssize_t(w.frequency.size())});
      }, "M-orthonormal eigenvectors [kg^-1/2], shape (ndof, W)");
  py::class_<ModesFile>(m, "ModesFile", "What modes.h5 holds (read_modes).")
      .def_readonly("spectra", &ModesFile::spectra)
      .def_readonly("dominance_P", &ModesFile::dominance_P, "None in older files")
      .def_readonly("dominance_S", &ModesFile::dominance_S)
      .def_readonly("modes", &ModesFile::modes, "None when the file has neither full nor window modes")
      .def_readonly("full", &ModesFile::full, "True: modes is the full spectrum; False: the window")
      .def_readonly("window", &ModesFile::window, "the window with its vectors (ModesWindowFile), None without one");
  m.def("read_modes", &read_modes, py::arg("path"), "Read DIR/modes.h5 (checked; InputError names the file).");
}

}  // namespace

void bind_io(py::module_& m) {
  py::class_<SavedPacking>(m, "SavedPacking", "A packing read from packing.h5.")
      .def_readonly("packing", &SavedPacking::packing)
      .def_readonly("contacts", &SavedPacking::contacts)
      .def_readonly("parameters", &SavedPacking::parameters, "canonical text of the keys that made it")
      .def_readonly("seed", &SavedPacking::seed);
  m.def("read_packing", &load_packing, py::arg("path"), py::arg("skin") = 0.0,
        "Read and check DIR/packing.h5 (contacts listed with `skin` [m]). InputError names the file.");
  m.def("read_pulse", &read_pulse_h5, py::arg("path"),
        "Read DIR/pulse.h5 into a PulseResult (checked). InputError names the file and dataset.");
  m.def("read_analysis", &read_analysis_h5, py::arg("path"),
        "Read DIR/analysis.h5 into an AnalysisFile (checked). InputError names the file.");
  bind_modes_file(m);
}

}  // namespace grainwave::python
