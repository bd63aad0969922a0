#!/usr/bin/env bash
# Install what is missing, build, and run the main job on the default case:
# the paper's Da = 2 delta_bar packing, relaxed; its modes (DOS, spectral
# function, band gaps); the P pulse and its analyses; the cross-check of the
# two; figures and the report.  About a minute on one core.  Builds only the
# `grainwave` target (the CLI and its library); scripts/test.sh builds the rest.
#   scripts/demo.sh [CASE] [OUTPUT_DIR]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh" grainwave
build_dir="${GRAINWAVE_BUILD_DIR:-$here/build}"
case_file="${1:-$here/cases/default.toml}"
out="${2:-$here/out/default}"
"$build_dir/grainwave" run "$case_file" -o "$out"
