// run/: the command line's stages, writing their files into a directory
// and returning their summary.json parts (as JSON text; grainwave/__init__.py
// gives dicts).
#include <pybind11/stl.h>

#include <filesystem>

#include "bindings.hpp"
#include "grainwave/run/stages.hpp"
#include "grainwave/run/summary.hpp"

namespace grainwave::python {

void bind_run(py::module_& m) {
  m.def(
      "_run_modes_stage",
      [](const Case& c, const PreparedPacking& prep, const std::string& dir) {
        py::gil_scoped_release release;
        std::filesystem::create_directories(dir);
        return to_json(run_modes_stage(c, prep, dir, false)).dump();
      },
      py::arg("case"), py::arg("prepared"), py::arg("directory"));
  m.def(
      "_run_pulse_stage",
      [](const Case& c, const PreparedPacking& prep, const std::string& dir) {
        py::gil_scoped_release release;
        std::filesystem::create_directories(dir);
        return to_json(run_pulse_stage(c, prep, dir, false)).dump();
      },
      py::arg("case"), py::arg("prepared"), py::arg("directory"));
}

}  // namespace grainwave::python
