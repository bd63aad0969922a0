#!/usr/bin/env bash
# Install what is missing, build, and run the default test suite (ctest).
#   scripts/test.sh           # default suite (everything but [slow])
#   scripts/test.sh --slow    # only the full-size paper runs ([slow])
#   scripts/test.sh --all     # both
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
build_dir="${GRAINWAVE_BUILD_DIR:-$here/build}"
jobs="$(nproc 2>/dev/null || echo 2)"
case "${1:-}" in
  --slow) exec ctest --test-dir "$build_dir" -L slow --output-on-failure ;;
  --all) exec ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" ;;
  "") exec ctest --test-dir "$build_dir" -LE slow --output-on-failure -j "$jobs" ;;
  *) echo "usage: scripts/test.sh [--slow|--all]" >&2; exit 2 ;;
esac
