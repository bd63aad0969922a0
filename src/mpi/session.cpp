#include "grainwave/mpi/session.hpp"

#include <mpi.h>
#include <slepcsys.h>

#include <cstdlib>

#include "grainwave/mpi/module.hpp"

namespace grainwave::mpi {

namespace {
bool started = false;
int* saved_argc = nullptr;
char*** saved_argv = nullptr;
}  // namespace

void start() {
  if (started) return;
  int ready = 0;
  MPI_Initialized(&ready);
  if (!ready) MPI_Init(saved_argc, saved_argv);
  // PETSc reads PETSC_OPTIONS; the command line (grainwave's -o DIR ...) is not PETSc's.
  PetscOptionsSetValue(nullptr, "-no_signal_handler", nullptr);
  SlepcInitialize(nullptr, nullptr, nullptr, nullptr);
  started = true;
}

Session::Session(int* argc, char*** argv) {
  saved_argc = argc;
  saved_argv = argv;
  if (launched_by_mpi()) start();
}

Session::~Session() {
  if (!started) return;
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
