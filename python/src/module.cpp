// The extension module grainwave._grainwave (docs/python.md).  Bad input
// raises grainwave.InputError (a ValueError; the command line's exit code
// 2), std::invalid_argument ValueError, numerical failure RuntimeError.
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "grainwave/util/errors.hpp"
#include "grainwave/util/threads.hpp"
#include "grainwave/version.hpp"

namespace py = pybind11;

PYBIND11_MODULE(_grainwave, m) {
  m.doc() = "grainwave: lattice dynamics of granular packings (normal modes, Bloch dispersion, DEM pulse). "
            "All quantities SI: m, kg, s, N, Pa, Hz (angular: rad/s, rad/m).";
  m.attr("__version__") = grainwave::version;
  py::register_exception<grainwave::InputError>(m, "InputError", PyExc_ValueError);
  m.def("set_library_threads", &grainwave::set_library_threads, py::arg("n"),
        "Threads the numerical libraries (OpenBLAS, CHOLMOD's OpenMP) may use (the command line's "
        "--library-threads; default 1). Results do not depend on it, except the window of modes in its last bits.");
  m.def("library_threads", &grainwave::library_threads, "The thread count last set (1 before any call).");
  m.def("set_threads", &grainwave::set_threads, py::arg("n"),
        "Threads of grainwave's own loops: DEM forces, KPM, assembly (the command line's --threads; default 1 "
        "here). Results are the same bits for any count.");
  m.def("threads", &grainwave::threads, "The thread count of grainwave's own loops (1 before any call).");
  grainwave::set_library_threads(1);  // as the command line: --library-threads 1 unless asked
  grainwave::python::bind_core(m);
  grainwave::python::bind_statics(m);
  grainwave::python::bind_modes(m);
  grainwave::python::bind_bloch(m);
  grainwave::python::bind_pulse(m);
  grainwave::python::bind_io(m);
  grainwave::python::bind_run(m);
}
