#!/usr/bin/env bash
# Install what is missing, build, and run the main job on the default case:
# build and relax the paper's Da = 2 delta_bar packing and print its summary.
#   scripts/demo.sh [CASE] [OUTPUT_DIR]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
build_dir="${GRAINWAVE_BUILD_DIR:-$here/build}"
case_file="${1:-$here/cases/default.toml}"
out="${2:-$here/out/default}"
"$build_dir/grainwave" pack "$case_file" -o "$out"
echo "results: $out (summary.json, packing.h5, packing.data)"
