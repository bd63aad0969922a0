#pragma once
// The CLI's side of the distributed route's module (grainwave/mpi/module.hpp):
// found beside the executable (the build tree) or in the installed module
// folder, opened once, never closed (MPI and PETSc are not unloaded).
#include <string>

#include "grainwave/mpi/module.hpp"

namespace grainwave::cli {

/// For the lifetime of main: keeps argc and argv for MPI_Init, opens the
/// module at once when started by an MPI launcher, and ends MPI (the
/// module's end()) when it goes, if the module was opened.
class MpiModuleSession {
 public:
  MpiModuleSession(int* argc, char*** argv);
  ~MpiModuleSession();
  MpiModuleSession(const MpiModuleSession&) = delete;
  MpiModuleSession& operator=(const MpiModuleSession&) = delete;
  /// Why the module could not be opened under the launcher ("" if it was, or was not needed).
  const std::string& error() const { return error_; }

 private:
  std::string error_;
};

/// The module, opened (and begun) now if it is not yet; throws
/// std::runtime_error naming the paths tried and why each failed.
const mpi::Module& open_mpi_module();
/// The module if it is open, else nullptr.
const mpi::Module* opened_mpi_module();
/// Rank in MPI_COMM_WORLD: 0 unless the module is open and MPI started.
int mpi_rank();

}  // namespace grainwave::cli
