# GRAINWAVE_MPI: the distributed modes route of src/mpi (PETSc and SLEPc over
# MPI; Debian 12: libpetsc-real3.18-dev, libslepc-real3.18-dev,
# libopenmpi-dev, openmpi-bin; scripts/setup.sh --mpi installs them).
# Default ON when MPI (find_package(MPI)) and PETSc and SLEPc (pkg-config
# PETSc.pc, SLEPc.pc) are all found, OFF otherwise; ON without them is an
# error.  Defines the imported targets PkgConfig::GRAINWAVE_PETSC,
# PkgConfig::GRAINWAVE_SLEPC and MPI::MPI_CXX.
find_package(PkgConfig REQUIRED)
pkg_check_modules(GRAINWAVE_PETSC QUIET IMPORTED_TARGET PETSc)
pkg_check_modules(GRAINWAVE_SLEPC QUIET IMPORTED_TARGET SLEPc)
# MPI is looked for only when PETSc and SLEPc are there (or the route is asked
# for): openmpi-bin alone (LAMMPS pulls it in) ships compiler wrappers whose
# include directory comes with libopenmpi-dev, and FindMPI's test compile
# then fails the configuration instead of reporting MPI as not found.
if((GRAINWAVE_PETSC_FOUND AND GRAINWAVE_SLEPC_FOUND) OR GRAINWAVE_MPI)
  find_package(MPI QUIET COMPONENTS CXX)
endif()
if(MPI_CXX_FOUND AND GRAINWAVE_PETSC_FOUND AND GRAINWAVE_SLEPC_FOUND)
  set(GRAINWAVE_MPI_DEFAULT ON)
else()
  set(GRAINWAVE_MPI_DEFAULT OFF)
endif()
option(GRAINWAVE_MPI "The distributed modes route: solver = \"slepc\" under mpirun (src/mpi; PETSc, SLEPc, MPI)"
       ${GRAINWAVE_MPI_DEFAULT})
if(GRAINWAVE_MPI)
  if(NOT (MPI_CXX_FOUND AND GRAINWAVE_PETSC_FOUND AND GRAINWAVE_SLEPC_FOUND))
    message(FATAL_ERROR "GRAINWAVE_MPI=ON needs MPI (found: ${MPI_CXX_FOUND}), PETSc.pc (${GRAINWAVE_PETSC_FOUND}) "
                        "and SLEPc.pc (${GRAINWAVE_SLEPC_FOUND}): scripts/setup.sh --mpi installs them")
  endif()
  find_program(GRAINWAVE_MPIEXEC NAMES mpirun mpiexec REQUIRED)
  message(STATUS "GRAINWAVE_MPI: PETSc ${GRAINWAVE_PETSC_VERSION}, SLEPc ${GRAINWAVE_SLEPC_VERSION}, ${GRAINWAVE_MPIEXEC}")
else()
  message(STATUS "GRAINWAVE_MPI: off (the serial build; -DGRAINWAVE_MPI=ON needs MPI, PETSc and SLEPc)")
endif()
