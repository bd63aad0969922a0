#include "grainwave/mpi/session.hpp"

#include <mpi.h>
#include <slepcsys.h>

#include <cstdlib>

namespace grainwave::mpi {

namespace {
bool started = false;
}

Session::Session(int* argc, char*** argv) {
  MPI_Init(argc, argv);
  // PETSc reads PETSC_OPTIONS; the command line (grainwave's -o DIR ...) is not PETSc's.
  PetscOptionsSetValue(nullptr, "-no_signal_handler", nullptr);
  SlepcInitialize(nullptr, nullptr, nullptr, nullptr);
  started = true;
}

Session::~Session() {
  SlepcFinalize();
  MPI_Finalize();
  started = false;
}

int rank() {
  int r = 0;
  if (started) MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int size() {
  int s = 1;
  if (started) MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

void abort(int code) {
  if (started) MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

}  // namespace grainwave::mpi
