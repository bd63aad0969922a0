#!/usr/bin/env bash
# The installed package, as another project sees it: install the build tree
# into a temporary prefix, build tests/install/consumer with CMake
# (find_package(grainwave)) and the same main.cpp with pkg-config, run both.
# Each must print the top of the crystal's P branch, the closed form
#   f_max = 2 sqrt(2 (k - k delta / d) / m) / (2 pi),  d = 2 a - delta,  m = 4/3 pi a^3 rho
# (docs/theory.md section 9; the default case: k = 1e5 N/m, delta = 1e-6 m,
# a = 1e-3 m, rho = 2000 kg/m^3), and, given a directory, finish a whole run.
#   tests/install/install_test.sh BUILD_DIR PKGCONFIG_DIR [COMPILER_LAUNCHER]
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/consumer"
build="$1" pcdir="$2" launcher="${3:-}"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/grainwave-install.XXXXXX")"
trap '[[ -n ${KEEP:-} ]] || rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"
fail() { echo "install test: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" >"$tmp/install.log" || { cat "$tmp/install.log"; fail "cmake --install failed"; }
for f in bin/grainwave include/grainwave/version.hpp include/grainwave/run/case.hpp \
         share/doc/grainwave/README.md share/bash-completion/completions/grainwave "$pcdir/grainwave.pc"; do
  [[ -f "$prefix/$f" ]] || fail "$f not installed"
done
"$prefix/bin/grainwave" --version | grep -qx "grainwave [0-9]*\.[0-9]*\.[0-9]*" || fail "installed grainwave --version"

expected="$(awk 'BEGIN { pi = atan2(0, -1); k = 1e5; delta = 1e-6; a = 1e-3; rho = 2000;
  d = 2 * a - delta; m = 4 / 3 * pi * a^3 * rho; printf "%.15e", 2 * sqrt(2 * (k - k * delta / d) / m) / (2 * pi) }')"
check() {  # check NAME EXECUTABLE: its f_max and a run into $tmp/run-NAME
  local out got
  out="$("$2" "$tmp/run-$1")" || fail "$1 consumer failed"
  got="$(sed -n 's/^f_max_hz //p' <<<"$out")"
  awk -v g="$got" -v e="$expected" 'BEGIN { r = (g - e) / e; exit !(g != "" && r < 1e-10 && r > -1e-10) }' ||
    fail "$1 consumer: f_max_hz = '$got', closed form $expected"
  for f in summary.json packing.h5 modes.h5 pulse.h5 analysis.h5 report.md; do
    [[ -f "$tmp/run-$1/$f" ]] || fail "$1 consumer: the run wrote no $f"
  done
  echo "$1 consumer: f_max = $got Hz (closed form $expected Hz), run complete"
}

cmake -S "$src" -B "$tmp/cmake" -DCMAKE_PREFIX_PATH="$prefix" ${launcher:+-DCMAKE_CXX_COMPILER_LAUNCHER=$launcher} \
  >"$tmp/configure.log" 2>&1 || { cat "$tmp/configure.log"; fail "find_package(grainwave) consumer: configure failed"; }
cmake --build "$tmp/cmake" >"$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; fail "find_package(grainwave) consumer: build failed"; }
check cmake "$tmp/cmake/consumer"

flags="$(PKG_CONFIG_PATH="$prefix/$pcdir" pkg-config --cflags --libs --static grainwave)" || fail "pkg-config grainwave"
# shellcheck disable=SC2086  # the flags are words
$launcher c++ "$src/main.cpp" -o "$tmp/pkg-config-consumer" $flags || fail "pkg-config consumer: c++ main.cpp $flags failed"
check pkg-config "$tmp/pkg-config-consumer"
