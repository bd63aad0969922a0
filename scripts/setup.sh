#!/usr/bin/env bash
# Installs the Debian 12 packages grainwave needs (only those missing) and
# configures + builds the project in ./build.  Idempotent: when everything is
# present it installs nothing and the build is incremental.
#
#   scripts/setup.sh            # install missing packages, build everything (Release)
#   scripts/setup.sh grainwave  # ... build only these targets (the CLI and its library)
#   GRAINWAVE_BUILD_DIR=dir scripts/setup.sh
#   scripts/setup.sh --mpi [targets]   # also MPI, PETSc, SLEPc (the distributed route, docs/scaling.md);
#                                      # or GRAINWAVE_SETUP_MPI=1.  The build turns GRAINWAVE_MPI on
#                                      # whenever they are installed.
set -euo pipefail

with_mpi="${GRAINWAVE_SETUP_MPI:-0}"
if [[ ${1:-} == --mpi ]]; then
  with_mpi=1
  shift
fi

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${GRAINWAVE_BUILD_DIR:-$here/build}"

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libspectra-dev libarpack2-dev libsuitesparse-dev
  libopenblas-dev liblapack-dev libfftw3-dev
  catch2 libtomlplusplus-dev libcli11-dev libhdf5-dev nlohmann-json3-dev
  gnuplot-nox universal-ctags help2man
  lammps openmpi-bin
  python3-dev python3-pybind11 python3-numpy python3-scipy python3-matplotlib python3-h5py
  python3-ase python3-meshio python3-vtk9
)
if [[ $with_mpi == 1 ]]; then
  packages+=(openmpi-bin libopenmpi-dev libpetsc-real3.18-dev libslepc-real3.18-dev)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  if [[ $(id -u) -ne 0 ]]; then
    echo "setup: packages are missing and this is not root; run as root or install: ${missing[*]}" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  # PETSc pulls in the MPI build of HDF5, whose hdf5.pc alternative then wins:
  # grainwave links the serial HDF5, so point hdf5.pc back at it.
  serial_pc=/usr/lib/x86_64-linux-gnu/pkgconfig/hdf5-serial.pc
  if [[ $with_mpi == 1 && -f $serial_pc ]]; then
    update-alternatives --set hdf5.pc "$serial_pc" >/dev/null
  fi
else
  echo "setup: all packages present"
fi

jobs="$(nproc 2>/dev/null || echo 2)"
if [[ ! -f "$build_dir/CMakeCache.txt" ]]; then
  cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release >/dev/null
fi
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build "$build_dir" -j "$jobs" "${targets[@]}"
