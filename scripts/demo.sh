#!/usr/bin/env bash
# The main job: installs what is missing, builds a Release, and runs the
# product end to end on inputs it generates itself: the offline pipeline
# (generate, balance, triangulate, check, encode), then a server session
# (diameshd on ./data, meshes from synthetic fields, streamed refinements,
# extraction to .vtu, stats with diamond bytes against explicit bytes).
# DIAMESH_DEMO_PORT picks the loopback port (default 50051).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DDIAMESH_BENCHMARKS=OFF
# Only what the demo runs (the two binaries, the Python package), not the tests: on two cores the first
# build takes about 5 minutes, a rebuild seconds.
echo "== building diamesh, diameshd and the Python package (the first build takes a few minutes)"
python_package=$(grep -q '^DIAMESH_PYTHON:BOOL=ON' build/CMakeCache.txt && echo diamesh_python_package || true)
cmake --build build -j "$(nproc)" --target diamesh diameshd $python_package
out=demo-out
mkdir -p "$out"
bin=build/bin/diamesh

echo "== offline: an adaptive 3D octree refined around a sphere"
$bin generate --dim 3 --kind sphere --level 7 --out "$out/sphere.cubes"
echo "== balance (edge)"
$bin balance --in "$out/sphere.cubes" --out "$out/sphere-balanced.cubes"
echo "== triangulate (Algorithm 2); counts next to Theorem 5.1's bounds"
$bin triangulate --in "$out/sphere-balanced.cubes" --no-balance --out "$out/sphere.simplices" --vtu "$out/sphere.vtu"
echo "== check the triangulation"
$bin check --mesh "$out/sphere.simplices" --cubes "$out/sphere-balanced.cubes"
echo "== encode as diamonds, and check the decoded mesh"
$bin encode --in "$out/sphere-balanced.cubes" --no-balance --out "$out/sphere.diamonds"
$bin check --mesh "$out/sphere.diamonds"
echo "== the same in 4D, refined towards a point"
$bin generate --dim 4 --kind point --level 6 --out "$out/point4.cubes"
$bin triangulate --in "$out/point4.cubes" --out "$out/point4.simplices"
$bin check --mesh "$out/point4.simplices"
$bin triangulate --in "$out/point4.cubes" --out "$out/point4-t0.5.vtu" --slice t=0.5  # a 3D frame

port=${DIAMESH_DEMO_PORT:-50051}
server=127.0.0.1:$port
echo "== server: diameshd on ./data, listening on $server (log: $out/diameshd.log)"
build/bin/diameshd --listen "$server" --data-dir ./data 2>"$out/diameshd.log" &
pid=$!
stop_server() {
  if kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid"
    wait "$pid" || true
  fi
}
trap stop_server EXIT
for _ in $(seq 1 100); do
  if $bin health --server "$server" >/dev/null 2>&1; then break; fi
  if ! kill -0 "$pid" 2>/dev/null; then
    echo "diameshd exited; its log:" >&2
    cat "$out/diameshd.log" >&2
    exit 1
  fi
  sleep 0.1
done
DIAMESH=$bin SERVER=$server OUT=$out scripts/demo-session.sh
if [[ -n "$python_package" ]]; then
  echo "== Python: the package offline and as a client (examples/)"
  PYTHONPATH=build/python /usr/bin/python3 examples/volume_to_isosurface.py "$out"
  PYTHONPATH=build/python /usr/bin/python3 examples/server_session.py "$server"
fi
echo "== stop the server (SIGTERM)"
kill -TERM "$pid"
wait "$pid"
trap - EXIT
echo "outputs in $out/ (open sphere.vtu, octree.vtu and diamonds.vtu in ParaView)"
