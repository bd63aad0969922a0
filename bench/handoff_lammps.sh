#!/usr/bin/env bash
# Times one case's pulse as whole processes, side by side: grainwave's own
# (`grainwave pulse CASE`, the packing reused, so the integration, the
# recording, pulse.h5 and the analyses) and LAMMPS's on the deck that
# `grainwave export-lammps CASE` writes (`mpirun -np NP lmp -in in.pulse`,
# then `grainwave import-lammps`).  Both runs start from the same relaxed
# packing (packing.h5 of the export).  A B A B ..., best of REPEATS each;
# prints the times, the ratio and the load average (docs/lammps.md).
#
#   bench/handoff_lammps.sh CASE [NP] [REPEATS]
#   GRAINWAVE=build/grainwave  GRAINWAVE_THREADS=2  WORK=/tmp/handoff-bench
set -euo pipefail

case_file=${1:?usage: bench/handoff_lammps.sh CASE [NP] [REPEATS]}
np=${2:-2}
repeats=${3:-3}
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
gw=${GRAINWAVE:-$here/build/grainwave}
threads=${GRAINWAVE_THREADS:-$(nproc)}
work=${WORK:-$(mktemp -d "${TMPDIR:-/tmp}/handoff-bench.XXXXXX")}
for p in "$gw" lmp mpirun; do
  command -v "$p" >/dev/null || { echo "handoff_lammps: $p not found" >&2; exit 1; }
done
mpi_root=()
[[ $(id -u) -eq 0 ]] && mpi_root=(--allow-run-as-root)

"$gw" export-lammps "$case_file" -o "$work/lammps" -q
mkdir -p "$work/own"
cp "$work/lammps/packing.h5" "$work/own/packing.h5"  # the same relaxed packing, reused by grainwave pulse

now() { date +%s.%N; }
best_own=inf best_lmp=inf best_imp=inf
min() { awk -v a="$1" -v b="$2" 'BEGIN { print (b == "inf" || a < b) ? a : b }'; }
for ((r = 1; r <= repeats; r++)); do
  t0=$(now)
  "$gw" --threads "$threads" pulse "$case_file" -o "$work/own" -q
  t1=$(now)
  (cd "$work/lammps" && mpirun "${mpi_root[@]}" -np "$np" lmp -in in.pulse -log log.lammps -screen none)
  t2=$(now)
  "$gw" import-lammps "$work/lammps" -q
  t3=$(now)
  own=$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')
  lmp=$(awk -v a="$t1" -v b="$t2" 'BEGIN { print b - a }')
  imp=$(awk -v a="$t2" -v b="$t3" 'BEGIN { print b - a }')
  echo "run $r: grainwave pulse ${own} s; mpirun -np $np lmp ${lmp} s; import-lammps ${imp} s"
  best_own=$(min "$own" "$best_own"); best_lmp=$(min "$lmp" "$best_lmp"); best_imp=$(min "$imp" "$best_imp")
done
steps=$(awk '/^run /{ print $2 }' "$work/lammps/in.pulse")
particles=$(awk '/ atoms$/{ print $1; exit }' "$work/lammps/packing.data")
echo "case $case_file: $particles particles, $steps steps; best of $repeats"
echo "  grainwave pulse (--threads $threads): $best_own s"
echo "  LAMMPS (mpirun -np $np lmp -in in.pulse): $best_lmp s (+ import-lammps $best_imp s)"
awk -v a="$best_lmp" -v b="$best_own" 'BEGIN { printf "  LAMMPS / grainwave: %.2f\n", a / b }'
echo "  load average: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "  files in $work"
