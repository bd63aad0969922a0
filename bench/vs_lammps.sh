#!/usr/bin/env bash
# grainwave's DEM pulse against stock LAMMPS, whole process against whole
# process, one thread each, measured side by side (A B A B ..., best of N).
#
#   bench/vs_lammps.sh [BUILD_DIR (default build)] [REPEATS (default 3)] [friction|frictionless|both]
#
# For each contact law: `grainwave pack` writes the relaxed packing
# (packing.data) of bench/lammps/p_LAW.toml; then, alternately,
#   grainwave --threads 1 pulse p_LAW.toml -o DIR     (build and relax, pulse, analyses, pulse.h5)
#   grainwave --threads 1 pulse p_LAW-data.toml -o DIR  (the same, started from packing.data as it is)
#   lmp -in bench/lammps/pulse.lmp -var data packing.data ...  (the same pulse, from packing.data)
# each under /usr/bin/time -f "%e %U %S" (wall, user, system seconds).
# p_LAW-data.toml is p_LAW.toml with [packing] lammps_data = packing.data
# and [relax] method = "none": like LAMMPS it starts from the relaxed packing
# as it is (without "none" the relaxation would take it up again: the
# crystal's residual, ~1e-10 of the mean contact force, is the round-off of
# its positions).  Prints every run and the ratio of the best wall and
# the best user+system times of each grainwave run to LAMMPS's.  LMP
# (default lmp) names the LAMMPS binary.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
repeats=${2:-3}
which=${3:-both}
gw=$build/grainwave
lmp=${LMP:-lmp}
export OMP_NUM_THREADS=1
work=$(mktemp -d "${TMPDIR:-/tmp}/gw-vs-lammps.XXXXXX")
trap 'rm -rf "$work"' EXIT

# timed NAME CMD...: runs CMD, appends "NAME wall user sys" to $work/times
timed() {
  local name=$1
  shift
  /usr/bin/time -f "%e %U %S" -o "$work/t" "$@" >/dev/null 2>"$work/err" || { cat "$work/err" >&2; return 1; }
  echo "$name $(cat "$work/t")" | tee -a "$work/times"
}

laws=(friction frictionless)
[ "$which" = both ] || laws=("$which")
for law in "${laws[@]}"; do
  case_file=$here/lammps/p_$law.toml
  "$gw" --threads 1 -q pack "$case_file" -o "$work/pack-$law"
  data=$work/pack-$law/packing.data
  h=$(sed -n 's/.* h=\([0-9.eE+-]*\) .*/\1/p' "$data" | head -n 1)
  sed "s|^seed = 1\$|seed = 1\nlammps_data = \"$data\"|" "$case_file" >"$work/p_$law-data.toml"
  grep -q '^lammps_data' "$work/p_$law-data.toml" || { echo "vs_lammps.sh: no 'seed = 1' line in $case_file" >&2; exit 1; }
  grep -q '^\[relax\]' "$case_file" && { echo "vs_lammps.sh: $case_file has a [relax] table" >&2; exit 1; }
  printf '\n[relax]\nmethod = "none"\n' >>"$work/p_$law-data.toml"
  friction=0
  [ "$law" = friction ] && friction=1
  lmp_args=(-in "$here/lammps/pulse.lmp" -screen none
            -var data "$data" -var h "$h" -var kn 1e5 -var kt 2e4 -var mu 0.5
            -var dt 3.3333333333333335e-07 -var steps 4500 -var every 3 -var v 0.01 -var friction "$friction")
  : >"$work/times"
  for ((r = 1; r <= repeats; ++r)); do
    timed "grainwave-$law" "$gw" --threads 1 -q pulse "$case_file" -o "$work/gw-$law-$r"
    timed "grainwave-data-$law" "$gw" --threads 1 -q pulse "$work/p_$law-data.toml" -o "$work/gwd-$law-$r"
    timed "lammps-$law" "$lmp" "${lmp_args[@]}" -var out "$work/lmp-$law-$r.layers" -log "$work/lmp-$law-$r.log"
  done
  awk -v law="$law" '
    { w = $2; c = $3 + $4; k = ($1 ~ /^grainwave-data/) ? "d" : ($1 ~ /^grainwave/) ? "g" : "l";
      if (!(k in bw) || w < bw[k]) bw[k] = w; if (!(k in bc) || c < bc[k]) bc[k] = c }
    END { printf "%s: best wall grainwave %.3f s, LAMMPS %.3f s: ratio %.1f; best user+sys %.3f s, %.3f s: ratio %.1f\n",
                 law, bw["g"], bw["l"], bw["l"] / bw["g"], bc["g"], bc["l"], bc["l"] / bc["g"];
          printf "%s, grainwave from packing.data: best wall %.3f s: ratio %.1f; best user+sys %.3f s: ratio %.1f\n",
                 law, bw["d"], bw["l"] / bw["d"], bc["d"], bc["l"] / bc["d"] }' "$work/times"
done
echo "load average: $(cut -d ' ' -f 1-3 /proc/loadavg)"
