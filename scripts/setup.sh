#!/usr/bin/env bash
# Installs the Debian 12 packages grainwave needs (only those missing) and
# configures + builds the project in ./build.  Idempotent: when everything is
# present it installs nothing and the build is incremental.
#
#   scripts/setup.sh            # install missing packages, build everything (Release)
#   scripts/setup.sh grainwave  # ... build only these targets (the CLI and its library)
#   GRAINWAVE_BUILD_DIR=dir scripts/setup.sh
set -euo pipefail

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
