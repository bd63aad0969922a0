#!/usr/bin/env bash
# The layout rules of docs/ARCHITECTURE.md, checked on the tree:
#   1. no source file over 700 lines;
#   2. no function over 120 lines (as universal-ctags reads the code: from
#      the line of a function's name to its end line);
#   3. an area includes only the areas its row of the dependency table allows;
#   4. only src/io opens files for writing (std::ofstream, fopen, H5Fcreate).
# Prints every violation; exits 1 if there is one.
#   scripts/check-layout.sh            # the whole tree
#   scripts/check-layout.sh DIR...     # rules 1 and 2 on these folders only
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
dirs=("$@"); ((${#dirs[@]})) || dirs=(src include tests bench)
status=0
command -v ctags >/dev/null || { echo "check-layout: universal-ctags is needed (scripts/setup.sh installs it)" >&2; exit 2; }
sources() { find "$@" -type f \( -name '*.cpp' -o -name '*.hpp' -o -name '*.inc' \) | sort; }

# 1. file length
while IFS= read -r f; do
  n=$(wc -l <"$f")
  if ((n > 700)); then echo "file $f: $n lines (limit 700)"; status=1; fi
done < <(sources "${dirs[@]}")

# 2. function length
while IFS=$'\t' read -r name file line end; do
  len=$((end - line + 1))
  if ((len > 120)); then echo "function $name ($file:$line): $len lines (limit 120)"; status=1; fi
done < <(sources "${dirs[@]}" | tr '\n' '\0' |
         xargs -0 ctags --language-force=C++ --kinds-C++=f --fields=+ne -x --_xformat='%N	%F	%n	%{end}' 2>/dev/null |
         awk -F'\t' '$4 != ""')

(($#)) && exit $status

# 3. dependencies between areas: AREA -> the areas it may include (besides itself).
declare -A allowed=(
  [util]=""
  [core]="util"
  [fit]="core util"
  [contact]="core util"
  [statics]="contact core util"
  [modes]="statics contact fit core util"
  [pulse]="statics contact fit core util"
  [crosscheck]="modes pulse statics contact fit core util"
  [io]="modes pulse statics contact core util"
  [run]="crosscheck io modes pulse statics contact fit core util"
  [mpi]="modes statics contact fit core util"
  [cli]="run mpi crosscheck io modes pulse statics contact fit core util"
)
for area in "${!allowed[@]}"; do
  for f in $(sources src/$area include/grainwave/$area 2>/dev/null); do
    for dep in $(grep -ho '#include "grainwave/[a-z_]*/' "$f" | sed 's|#include "grainwave/||; s|/$||' | sort -u); do
      [[ $dep == "$area" ]] && continue
      if [[ " ${allowed[$area]} " != *" $dep "* ]]; then
        echo "include $f: $area -> $dep is not allowed (allowed: ${allowed[$area]:-none})"; status=1
      fi
    done
  done
done

# 4. only io writes files
while IFS= read -r hit; do
  echo "write outside src/io: $hit"; status=1
done < <(grep -nE 'std::ofstream|[^a-z_]fopen\(|H5Fcreate' -r src include --include='*.cpp' --include='*.hpp' --include='*.inc' |
         grep -v '^src/io/' | grep -v '^include/grainwave/io/' || true)
exit $status
