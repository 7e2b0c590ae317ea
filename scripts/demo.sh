#!/usr/bin/env bash
# The main job: installs what is missing, builds a Release, and runs the
# product end to end on inputs it generates itself.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DDIAMESH_BENCHMARKS=OFF
cmake --build build -j "$(nproc)"
out=demo-out
mkdir -p "$out"
bin=build/bin/diamesh
echo "== an adaptive 3D octree refined around a sphere"
$bin generate --dim 3 --kind sphere --level 7 --out "$out/sphere.cubes"
echo "== balance (edge)"
$bin balance --in "$out/sphere.cubes" --out "$out/sphere-balanced.cubes"
echo "== triangulate (Algorithm 2); counts next to Theorem 5.1's bounds"
$bin triangulate --in "$out/sphere-balanced.cubes" --no-balance --out "$out/sphere.simplices" --vtu "$out/sphere.vtu"
echo "== check the triangulation"
$bin check --mesh "$out/sphere.simplices" --cubes "$out/sphere-balanced.cubes"
echo "== encode as diamonds, and decode"
$bin encode --in "$out/sphere-balanced.cubes" --no-balance --out "$out/sphere.diamonds"
$bin check --mesh "$out/sphere.diamonds"
echo "== the same in 4D, refined towards a point"
$bin generate --dim 4 --kind point --level 6 --out "$out/point4.cubes"
$bin triangulate --in "$out/point4.cubes" --out "$out/point4.simplices"
$bin check --mesh "$out/point4.simplices"
echo "outputs in $out/ (open sphere.vtu in ParaView)"
