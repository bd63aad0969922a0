#pragma once
// MPI, PETSc and SLEPc for the lifetime of the program (the CLI of an MPI
// build, -DGRAINWAVE_MPI=ON): initialised once in main, finalised when the
// Session goes.  Only src/mpi includes PETSc's headers; this one does not.
namespace grainwave::mpi {

/// MPI_Init + SlepcInitialize (PETSc options from the environment variable
/// PETSC_OPTIONS only: grainwave's own arguments are not PETSc's; PETSc's
/// signal handler off, so that grainwave's interrupt clean-up stays).
/// SlepcFinalize + MPI_Finalize on destruction.
class Session {
 public:
  Session(int* argc, char*** argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

int rank();   ///< of MPI_COMM_WORLD (0 before the Session)
int size();   ///< of MPI_COMM_WORLD (1 before the Session)
/// MPI_Abort(MPI_COMM_WORLD, code): ends every rank (an error inside a
/// collective operation, where the other ranks cannot be told to stop).
[[noreturn]] void abort(int code);

}  // namespace grainwave::mpi
