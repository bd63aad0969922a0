#pragma once
// MPI, PETSc and SLEPc for the lifetime of the program (the module of an MPI
// build, -DGRAINWAVE_MPI=ON, grainwave/mpi/module.hpp): made when the CLI
// opens the module, finalised when the CLI ends it.  Only src/mpi includes
// PETSc's headers; this one does not.
namespace grainwave::mpi {

/// MPI_Init + SlepcInitialize (PETSc options from the environment variable
/// PETSC_OPTIONS only: grainwave's own arguments are not PETSc's; PETSc's
/// signal handler off, so that grainwave's interrupt clean-up stays) when
/// the program was started by mpirun (or mpiexec, srun); otherwise only
/// when start() is called (the distributed route on one process), so that
/// the serial verbs do not pay for MPI.  SlepcFinalize + MPI_Finalize on
/// destruction, if started.
class Session {
 public:
  Session(int* argc, char*** argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

/// Starts MPI, PETSc and SLEPc now if they are not yet (after the Session is made).
void start();

int rank();   ///< of MPI_COMM_WORLD (0 before the Session)
int size();   ///< of MPI_COMM_WORLD (1 before the Session)
/// MPI_Abort(MPI_COMM_WORLD, code): ends every rank (an error inside a
/// collective operation, where the other ranks cannot be told to stop).
[[noreturn]] void abort(int code);

}  // namespace grainwave::mpi
