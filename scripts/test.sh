#!/usr/bin/env bash
# Install what is missing, build, and run the default test suite (ctest).
#   scripts/test.sh           # default suite (everything but [slow])
#   scripts/test.sh --slow    # only the full-size paper runs ([slow])
#   scripts/test.sh --all     # both
#   scripts/test.sh --sanitize  # default suite in an ASan + UBSan build (build-asan)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
build_dir="${GRAINWAVE_BUILD_DIR:-$here/build}"
jobs="$(nproc 2>/dev/null || echo 2)"
case "${1:-}" in
  --slow) exec ctest --test-dir "$build_dir" -L slow --output-on-failure ;;
  --all) exec ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" ;;
  --sanitize)
    # AddressSanitizer + UndefinedBehaviorSanitizer (GRAINWAVE_SANITIZE=ON):
    # library, CLI and tests in their own build directory; any report fails
    # the test.  Leaks inside the system libraries are suppressed in
    # scripts/lsan.supp (each entry says why).  No Python module: a
    # sanitized extension cannot be loaded by an unsanitized python3.
    asan_dir="${GRAINWAVE_ASAN_DIR:-$here/build-asan}"
    cmake -S "$here" -B "$asan_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGRAINWAVE_SANITIZE=ON \
      -DGRAINWAVE_BUILD_BENCH=OFF -DGRAINWAVE_PYTHON=OFF ${CMAKE_CXX_COMPILER_LAUNCHER:+-DCMAKE_CXX_COMPILER_LAUNCHER=$CMAKE_CXX_COMPILER_LAUNCHER} >/dev/null
    cmake --build "$asan_dir" -j "$jobs"
    export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
    export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
    export LSAN_OPTIONS="suppressions=$here/scripts/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
    exec ctest --test-dir "$asan_dir" -LE slow --output-on-failure -j "$jobs" ;;
  "") exec ctest --test-dir "$build_dir" -LE slow --output-on-failure -j "$jobs" ;;
  *) echo "usage: scripts/test.sh [--slow|--all|--sanitize]" >&2; exit 2 ;;
esac
