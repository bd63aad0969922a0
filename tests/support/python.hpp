#pragma once
// Readers outside the project (h5py, scipy, ASE, meshio, VTK) run as Python
// scripts: a test writes its script into a scratch folder, runs python3 on
// it (util/process.hpp, no shell) and reads the script's exit code; the
// script's output goes to a log beside it, shown when the test fails.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "grainwave/util/process.hpp"

namespace grainwave::test {

/// The interpreter that imports `module`: Debian's /usr/bin/python3 (where
/// the python3-* packages install) or the python3 on PATH; empty when neither.
inline std::string python_with(const std::string& module) {
  for (const std::string py : {"/usr/bin/python3", "python3"}) {
    if (py[0] == '/' ? !std::filesystem::exists(py) : !program_available(py)) continue;
    if (run_program({py, "-c", "import " + module}, {}, "/dev/null").ok()) return py;
  }
  return {};
}

/// True when some python3 imports `module`.
inline bool python_module(const std::string& module) { return !python_with(module).empty(); }

/// The result of one script: whether it ran and exited 0, and what it printed.
struct PythonRun {
  bool ok = false;
  std::string output;
};

/// Write `script` to DIR/NAME.py and run `PYTHON DIR/NAME.py args...`, PYTHON
/// the interpreter that imports `module` (python_with).
inline PythonRun run_python(const std::string& module, const std::filesystem::path& dir, const std::string& name,
                            const std::string& script, const std::vector<std::string>& args = {}) {
  const std::filesystem::path py = dir / (name + ".py"), log = dir / (name + ".log");
  std::ofstream(py) << script;
  std::filesystem::remove(log);
  std::vector<std::string> argv{python_with(module), py.string()};
  argv.insert(argv.end(), args.begin(), args.end());
  PythonRun r;
  r.ok = run_program(argv, {}, log).ok();
  std::ifstream in(log);
  std::stringstream s;
  s << in.rdbuf();
  r.output = s.str();
  return r;
}

}  // namespace grainwave::test
