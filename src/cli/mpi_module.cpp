#include "mpi_module.hpp"

#include <dlfcn.h>

#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "grainwave/version.hpp"

namespace grainwave::cli {

namespace fs = std::filesystem;

namespace {

int* saved_argc = nullptr;
char*** saved_argv = nullptr;
const mpi::Module* opened = nullptr;

/// Where the module may be: beside the executable (the build tree), then
/// the installed folder relative to it (GRAINWAVE_MODULE_DIR, set by CMake
/// from the install layout, e.g. ../lib/x86_64-linux-gnu/grainwave).
std::vector<fs::path> module_candidates() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path dir = ec ? fs::path(".") : exe.parent_path();
  std::vector<fs::path> paths{dir / mpi::module_file};
#ifdef GRAINWAVE_MODULE_DIR
  paths.push_back((dir / GRAINWAVE_MODULE_DIR / mpi::module_file).lexically_normal());
#endif
  return paths;
}

const mpi::Module& load() {
  std::string tried;
  for (const fs::path& path : module_candidates()) {
    // RTLD_GLOBAL: Open MPI's own components (dlopened by libmpi) look up
    // libmpi's symbols in the global scope.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL);
    if (!handle) {
      const char* why = dlerror();  // names the path
      tried += "\n  " + (why ? std::string(why) : path.string() + ": cannot be opened");
      continue;
    }
    using Entry = const mpi::Module* (*)();
    const auto entry = reinterpret_cast<Entry>(dlsym(handle, "grainwave_mpi_module"));
    const mpi::Module* m = entry ? entry() : nullptr;
    if (!m) {
      tried += "\n  " + path.string() + ": no grainwave_mpi_module() in it";
      continue;
    }
    if (std::strcmp(m->version, version) != 0) {
      tried += "\n  " + path.string() + ": the module of grainwave " + m->version + ", not of this grainwave " + version;
      continue;
    }
    return *m;
  }
  throw std::runtime_error(std::string("the distributed route (solver = \"slepc\", or a run under mpirun) needs the "
                                       "module ") + mpi::module_file + " of this build; tried:" + tried +
                           "\n(rebuild or reinstall grainwave with -DGRAINWAVE_MPI=ON)");
}

}  // namespace

const mpi::Module& open_mpi_module() {
  if (!opened) {
    const mpi::Module& m = load();
    m.begin(saved_argc, saved_argv);
    opened = &m;
  }
  return *opened;
}

const mpi::Module* opened_mpi_module() { return opened; }

int mpi_rank() { return opened ? opened->rank() : 0; }

MpiModuleSession::MpiModuleSession(int* argc, char*** argv) {
  saved_argc = argc;
  saved_argv = argv;
  if (!mpi::launched_by_mpi()) return;
  try {
    open_mpi_module();
  } catch (const std::exception& e) {
    error_ = e.what();
  }
}

MpiModuleSession::~MpiModuleSession() {
  if (opened) opened->end();
}

}  // namespace grainwave::cli
