#!/usr/bin/env bash
# Layout limits of docs/ARCHITECTURE.md: no source file over 700 lines, no
# function over 120 lines (as universal-ctags reads the code: from the line
# of a function's name to its end line).  Prints what is over, exits 1 if
# anything is.
#   scripts/check-layout.sh [DIR...]     (default: src include tests bench)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
dirs=("$@"); ((${#dirs[@]})) || dirs=(src include tests bench)
status=0
while IFS= read -r f; do
  n=$(wc -l <"$f")
  if ((n > 700)); then echo "file $f: $n lines (limit 700)"; status=1; fi
done < <(find "${dirs[@]}" -type f \( -name '*.cpp' -o -name '*.hpp' -o -name '*.inc' \))
while IFS=$'\t' read -r name file line end; do
  len=$((end - line + 1))
  if ((len > 120)); then echo "function $name ($file:$line): $len lines (limit 120)"; status=1; fi
done < <(find "${dirs[@]}" -type f \( -name '*.cpp' -o -name '*.hpp' -o -name '*.inc' \) -print0 |
         xargs -0 ctags --language-force=C++ --kinds-C++=f --fields=+ne -x --_xformat='%N	%F	%n	%{end}' 2>/dev/null |
         awk -F'\t' '$4 != ""')
exit $status
