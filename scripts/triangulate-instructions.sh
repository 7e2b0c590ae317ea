#!/usr/bin/env bash
# Instructions per cube of Triangulator::Run across the sizes of a scaling
# family, counted by callgrind: unlike the wall time of triangulate_bench
# --scaling, the count does not depend on the machine's other load, so it
# shows whether the work per cube stays flat; what it leaves out is the
# memory system (cache misses, page faults).
#
#   scripts/triangulate-instructions.sh [tiles|level] [P ...]
#
# Defaults: tiles 1 4 16 64 256 1000 (1.0e4 to 1.0e7 cubes, about 8
# minutes here). Needs build-bench (README) and valgrind.
set -euo pipefail
cd "$(dirname "$0")/.."
family=${1:-tiles}
shift || true
case "$family" in
  tiles) sizes=${*:-1 4 16 64 256 1000} ;;
  level) sizes=${*:-5 6 7 8 9} ;;
  *) echo "usage: $0 [tiles|level] [P ...]" >&2; exit 2 ;;
esac
bench=build-bench/bin/triangulate_bench
[[ -x $bench ]] || { echo "$bench is missing: build build-bench first (README)" >&2; exit 2; }
command -v valgrind >/dev/null || { echo "valgrind is missing (apt-get install valgrind)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '%8s %10s %12s %16s %12s\n' "$family" cubes simplices instructions "per cube"
lo='' hi=''
for p in $sizes; do
  out=$(valgrind --tool=callgrind --toggle-collect='diamesh::Triangulator::Run*' \
    --callgrind-out-file="$tmp/cg.out" "$bench" --once "$family" "$p" 2>"$tmp/err") || {
    cat "$tmp/err" >&2; exit 2; }
  cubes=$(sed -n 's/.*cubes \([0-9]*\) simplices.*/\1/p' <<<"$out")
  simplices=$(sed -n 's/.*simplices \([0-9]*\)$/\1/p' <<<"$out")
  ir=$(sed -n 's/^summary: \([0-9]*\)$/\1/p' "$tmp/cg.out")
  [[ -n $cubes && -n $ir ]] || { echo "could not read the counts for $family $p" >&2; exit 2; }
  per=$(awk -v a="$ir" -v b="$cubes" 'BEGIN { printf "%.1f", a / b }')
  printf '%8s %10s %12s %16s %12s\n' "$p" "$cubes" "$simplices" "$ir" "$per"
  lo=$(awk -v a="$per" -v b="${lo:-$per}" 'BEGIN { print (a < b ? a : b) }')
  hi=$(awk -v a="$per" -v b="${hi:-$per}" 'BEGIN { print (a > b ? a : b) }')
done
awk -v a="$hi" -v b="$lo" 'BEGIN { printf "instructions per cube, max/min = %.3f\n", a / b }'
