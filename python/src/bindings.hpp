#pragma once
// The binding functions of the module _grainwave, one per area
// (python/src/bind_AREA.cpp); module.cpp calls them in dependency order.
#include <pybind11/pybind11.h>

namespace grainwave::python {

namespace py = pybind11;

void bind_core(py::module_& m);     ///< FccSpec, ContactLaw, Packing, Case
void bind_statics(py::module_& m);  ///< ContactList, Structure, relaxation, Prepared
void bind_modes(py::module_& m);    ///< K and M, solve_modes, DOS, S(k, f), windows
void bind_bloch(py::module_& m);    ///< the crystal's Bloch matrix and closed forms
void bind_pulse(py::module_& m);    ///< run_pulse, PulseResult, the analyses
void bind_io(py::module_& m);       ///< the readers of packing.h5, pulse.h5, modes.h5, analysis.h5
void bind_run(py::module_& m);      ///< the stages of the command line, writing their files

}  // namespace grainwave::python
