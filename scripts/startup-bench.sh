#!/usr/bin/env bash
# diameshd's startup with much stored: M CUBES meshes of the 3D sphere
# octree of level L (default 4 of level 9: 21.7M tetrahedra each) are
# uploaded, then the server is restarted and timed until health answers
# SERVING and until ListMeshes answers, against the baseline measured in
# the same run: opening every mesh (a Stats call on each, which reads it
# into memory as a request does). RSS after health and after the opens.
#
#   bash scripts/startup-bench.sh [--meshes M] [--level L] [--bin DIR]
#
# Uses build-bench/bin (or --bin), a fresh directory under /tmp, and port
# 50777 on 127.0.0.1. Prints one line per figure.
set -euo pipefail
cd "$(dirname "$0")/.."
meshes=4 level=9 bin=build-bench/bin
while (($#)); do
  case "$1" in
    --meshes) meshes=$2; shift 2 ;;
    --level) level=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "startup-bench.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ -x $bin/diameshd && -x $bin/diamesh ]] || { echo "$bin has no diameshd and diamesh: build first" >&2; exit 2; }
work=$(mktemp -d /tmp/diamesh-startup.XXXXXX)
trap 'pkill -TERM -f "diameshd --listen 127.0.0.1:50777" 2>/dev/null || true; rm -rf "$work"' EXIT
addr=127.0.0.1:50777
now() { date +%s.%N; }
start() {
  "$bin/diameshd" --listen $addr --data_dir "$work/data" --quiet --no-sync >>"$work/server.log" 2>&1 &
  pid=$!
}
wait_healthy() { until "$bin/diamesh" health --server $addr >/dev/null 2>&1; do sleep 0.01; done; }
stop() { kill -TERM "$pid"; wait "$pid" || true; }

"$bin/diamesh" generate --dim 3 --kind sphere --level "$level" --out "$work/sphere.cubes" >/dev/null
start
wait_healthy
for i in $(seq "$meshes"); do
  "$bin/diamesh" create --server $addr --name "m$i" --dim 3 --max-level $((level + 1)) --kind cubes >/dev/null
  "$bin/diamesh" upload --server $addr --name "m$i" --cubes "$work/sphere.cubes" >/dev/null
done
simplices=$("$bin/diamesh" list --server $addr | awk '/simplices/ {for (i = 1; i < NF; i++) if ($(i + 1) == "simplices,") s += $i} END {print s}')
stop
echo "stored: $meshes meshes, $simplices tetrahedra, $(du -sh "$work/data" | cut -f1) on disk"

t0=$(now)
start
wait_healthy
t1=$(now)
"$bin/diamesh" list --server $addr >/dev/null
t2=$(now)
rss_start=$(ps -o rss= -p "$pid")
for i in $(seq "$meshes"); do "$bin/diamesh" stats --server $addr --name "m$i" >/dev/null; done
t3=$(now)
rss_open=$(ps -o rss= -p "$pid")
stop
awk -v h="$(echo "$t1 - $t0" | bc)" -v l="$(echo "$t2 - $t0" | bc)" -v o="$(echo "$t3 - $t2" | bc)" \
    -v rs="$rss_start" -v ro="$rss_open" -v s="$simplices" 'BEGIN {
  printf "start until health SERVING: %.3f s; until ListMeshes answered: %.3f s (goal <= 1 s: %s)\n", h, l, l <= 1 ? "PASS" : "FAIL"
  printf "baseline, opening every mesh afterwards: %.2f s; health / opening = %.4f\n", o, h / o
  printf "RSS after health: %.1f MB (%.3f B per stored tetrahedron); after opening all: %.1f MB (%.1f B per tetrahedron)\n", rs / 1024, rs * 1024 / s, ro / 1024, ro * 1024 / s
}'
