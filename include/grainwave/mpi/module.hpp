#pragma once
// The distributed route as a module loaded at run time (an MPI build,
// -DGRAINWAVE_MPI=ON): src/mpi is built into grainwave-mpi.so, which alone
// links MPI, PETSc and SLEPc.  The CLI opens it (dlopen) only when it runs
// under mpirun or a case asks for solver = "slepc", so that every other
// command starts without mapping the ~100 libraries PETSc brings (~0.08 s
// per process, docs/performance.md).  The module's references to the
// library (grainwave_core) resolve to the CLI's own copy, which exports its
// symbols: one copy of every setting (threads, the modes route).
//
// The module exports one C function, grainwave_mpi_module(), returning the
// table below; the CLI refuses a module of another grainwave version.
// No PETSc header here.
#include <cstdlib>

#include "grainwave/mpi/modes.hpp"

namespace grainwave::mpi {

struct Module {
  const char* version;  ///< grainwave::version of the build that made the module
  /// MPI_Init + SlepcInitialize when started by an MPI launcher, otherwise
  /// only at start() (one process: MPI as a singleton); argc and argv are
  /// kept for MPI_Init.  PETSc reads its options from PETSC_OPTIONS only.
  void (*begin)(int* argc, char*** argv);
  void (*end)();    ///< SlepcFinalize + MPI_Finalize, if started
  int (*rank)();    ///< of MPI_COMM_WORLD (0 when not started)
  int (*size)();    ///< of MPI_COMM_WORLD (1 when not started)
  void (*stop)();   ///< rank 0: ends serve() on the other ranks
  int (*serve)(const ContactLaw& law);  ///< ranks > 0: answer rank 0's commands until stop()
  // the route of grainwave/mpi/modes.hpp (rank 0): share_system,
  // kpm_spectrum_moments, window, participation_by_slices
  decltype(&mpi::share_system) share;
  decltype(&mpi::kpm_spectrum_moments) kpm;
  decltype(&mpi::window) modes_window;
  decltype(&mpi::participation_by_slices) slices;
};

/// The file name of the module.
inline constexpr const char* module_file = "grainwave-mpi.so";

/// Started by mpirun / mpiexec / srun (Open MPI, MPICH, PMIx, Slurm's PMI).
inline bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "MPI_LOCALNRANKS"})
    if (std::getenv(v)) return true;
  return false;
}

/// The rank the launcher gives this process (before MPI starts), 0 if it says none.
inline int launcher_rank() {
  for (const char* v : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
    if (const char* r = std::getenv(v)) return std::atoi(r);
  return 0;
}

}  // namespace grainwave::mpi

extern "C" {
/// The module's one entry point (src/mpi/module.cpp).
const grainwave::mpi::Module* grainwave_mpi_module();
}
