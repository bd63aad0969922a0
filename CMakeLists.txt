cmake_minimum_required(VERSION 3.25)
project(grainwave VERSION 0.1.0 LANGUAGES C CXX
  DESCRIPTION "lattice dynamics and sound waves in granular packings")
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)

option(GRAINWAVE_BUILD_TESTS "Build the Catch2 test suite" ON)
option(GRAINWAVE_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(GRAINWAVE_NATIVE "Compile for this machine's CPU (-march=native)" OFF)
option(GRAINWAVE_SANITIZE "AddressSanitizer + UndefinedBehaviorSanitizer build (scripts/test.sh --sanitize)" OFF)
option(GRAINWAVE_PYTHON "Build the Python module in python/ (skipped with a message when pybind11 is not found)" ON)
# The distributed modes route (src/mpi: PETSc + SLEPc over MPI, [modes]
# solver = "slepc"): on by default when MPI, PETSc and SLEPc are found
# (cmake/GrainwaveMpi.cmake); the serial build needs none of them.
include(GrainwaveMpi)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
pkg_check_modules(ARPACK REQUIRED IMPORTED_TARGET arpack)
# HDF5 through hdf5.pc (Debian: the serial library): FindHDF5 would need the C
# language in every project that finds grainwave.
pkg_check_modules(GRAINWAVE_HDF5 REQUIRED IMPORTED_TARGET hdf5)
set(BLA_VENDOR OpenBLAS)
find_package(BLAS REQUIRED)
find_package(LAPACK REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(CHOLMOD REQUIRED)  # cmake/FindCHOLMOD.cmake: CHOLMOD::CHOLMOD
find_path(SPECTRA_INCLUDE_DIR Spectra/SymEigsShiftSolver.h REQUIRED)

# Warnings live on an interface target, not in global flags.
add_library(grainwave_warnings INTERFACE)
target_compile_options(grainwave_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-deprecated-copy)

add_library(grainwave_options INTERFACE)
target_compile_features(grainwave_options INTERFACE cxx_std_20)
if(GRAINWAVE_NATIVE)
  target_compile_options(grainwave_options INTERFACE -march=native)
endif()

if(GRAINWAVE_SANITIZE)
  # Every grainwave target (library, CLI, tests, benchmarks) links through
  # grainwave_options; an undefined-behaviour report aborts the program.
  set(GRAINWAVE_SANITIZE_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_compile_options(grainwave_options INTERFACE ${GRAINWAVE_SANITIZE_FLAGS})
  target_link_options(grainwave_options INTERFACE ${GRAINWAVE_SANITIZE_FLAGS})
endif()

configure_file(include/grainwave/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/grainwave/version.hpp @ONLY)

# One folder per area (docs/ARCHITECTURE.md); the command-line front end
# (src/cli) is the executable, everything else the library.
set(GRAINWAVE_AREAS core contact statics modes pulse crosscheck fit io run util)
set(GRAINWAVE_SOURCES)
foreach(area ${GRAINWAVE_AREAS})
  file(GLOB_RECURSE area_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${area}/*.cpp)
  list(APPEND GRAINWAVE_SOURCES ${area_sources})
  if(area STREQUAL "pulse")
    set(GRAINWAVE_PULSE_SOURCES ${area_sources})
  endif()
endforeach()
# The library: libgrainwave.a, imported by other projects as grainwave::grainwave
# (cmake/GrainwaveInstall.cmake); the target keeps the name grainwave_core
# because `grainwave` is the executable.  Position-independent, so that a
# shared object (the Python module) can link it; no semantic interposition,
# so that -fPIC inlines as the default -fPIE did.
add_library(grainwave_core STATIC ${GRAINWAVE_SOURCES})
add_library(grainwave::grainwave ALIAS grainwave_core)
set_target_properties(grainwave_core PROPERTIES OUTPUT_NAME grainwave EXPORT_NAME grainwave
  POSITION_INDEPENDENT_CODE ON)
target_compile_options(grainwave_core PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-semantic-interposition>)
# The DEM pair loop vectorises its square roots only without errno (they are
# of non-negative numbers; nothing in src/pulse reads errno).  No contraction
# of a * b + c into FMA: the force loops exist in generic, AVX2 and AVX-512
# versions (the last one has FMA) that must round alike.  The flags apply to
# every file of the pulse area, so that code moved between its files keeps
# its rounding.
set_source_files_properties(${GRAINWAVE_PULSE_SOURCES} PROPERTIES COMPILE_OPTIONS
  "-fno-math-errno;-ffp-contract=off")
# The KPM block kernels (generic, AVX2 and AVX-512 versions) and the
# relaxation's block product (its AVX2 and AVX-512 clones) round alike only
# without FMA contraction.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/modes/kernels/bsr.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/statics/crystal_preconditioner.cpp PROPERTIES COMPILE_OPTIONS
  "-ffp-contract=off")
# Public: the headers (Eigen, nlohmann::json), C++20 and OpenMP (its flags
# decide how Eigen's templates compile: alike in the library and in its
# users).  Private: what only the library's sources include; a static
# library hands these on to the link alone.
target_include_directories(grainwave_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${SPECTRA_INCLUDE_DIR})
target_compile_features(grainwave_core PUBLIC cxx_std_20)
target_link_libraries(grainwave_core
  PUBLIC $<BUILD_INTERFACE:grainwave_options> Eigen3::Eigen nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX
  PRIVATE $<BUILD_INTERFACE:grainwave_warnings> tomlplusplus::tomlplusplus CHOLMOD::CHOLMOD PkgConfig::ARPACK
          PkgConfig::FFTW3 PkgConfig::GRAINWAVE_HDF5 LAPACK::LAPACK BLAS::BLAS)

add_executable(grainwave src/cli/main.cpp)
target_link_libraries(grainwave PRIVATE grainwave_warnings CLI11::CLI11)
if(NOT GRAINWAVE_MPI)
  target_link_libraries(grainwave PRIVATE grainwave_core)
else()
  # src/mpi: the module grainwave-mpi.so (grainwave/mpi/module.hpp), the one
  # binary that links MPI, PETSc and SLEPc; the CLI opens it only under
  # mpirun or for solver = "slepc", so that every other command starts
  # without them.  The module does not link grainwave_core: its references
  # resolve to the CLI's copy (the whole library, its symbols exported), so
  # that there is one copy of every setting.  Beside the executable in the
  # build tree; installed in LIBDIR/grainwave (cmake/GrainwaveInstall.cmake).
  file(GLOB_RECURSE GRAINWAVE_MPI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/mpi/*.cpp)
  add_library(grainwave_mpi MODULE ${GRAINWAVE_MPI_SOURCES})
  set_target_properties(grainwave_mpi PROPERTIES PREFIX "" OUTPUT_NAME grainwave-mpi
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  target_include_directories(grainwave_mpi PRIVATE $<TARGET_PROPERTY:grainwave_core,INTERFACE_INCLUDE_DIRECTORIES>)
  target_link_libraries(grainwave_mpi PRIVATE grainwave_options grainwave_warnings Eigen3::Eigen
                        nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX PkgConfig::GRAINWAVE_SLEPC
                        PkgConfig::GRAINWAVE_PETSC MPI::MPI_CXX)
  target_sources(grainwave PRIVATE src/cli/mpi_module.cpp)
  target_link_libraries(grainwave PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,grainwave_core>" ${CMAKE_DL_LIBS})
  set_target_properties(grainwave PROPERTIES ENABLE_EXPORTS ON)
  add_dependencies(grainwave grainwave_mpi)
  include(GNUInstallDirs)
  file(RELATIVE_PATH GRAINWAVE_MODULE_DIR ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR}/grainwave)
  target_compile_definitions(grainwave PRIVATE GRAINWAVE_MPI=1 GRAINWAVE_MODULE_DIR="${GRAINWAVE_MODULE_DIR}")
  target_compile_definitions(grainwave_core PRIVATE GRAINWAVE_MPI=1)  # case.cpp accepts solver = "slepc"
endif()

include(GrainwaveInstall)

if(GRAINWAVE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  # tests/mpi run `mpirun -np 2 grainwave modes` (skipped with a warning in the serial build).
  if(GRAINWAVE_MPI)
    target_compile_definitions(grainwave_tests PRIVATE GRAINWAVE_MPIEXEC="${GRAINWAVE_MPIEXEC}")
  endif()
endif()
if(GRAINWAVE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
# The Python module: python/CMakeLists.txt (its own folder), linked with
# grainwave::grainwave; it finds Python and pybind11 itself (a message and a
# skipped test when they are absent) and installs by its own rules.
if(GRAINWAVE_PYTHON)
  add_subdirectory(python)
endif()
