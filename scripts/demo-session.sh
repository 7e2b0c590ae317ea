#!/usr/bin/env bash
# A client session against a running diameshd: create meshes from synthetic
# fields, stream refinements, extract them (.vtu and .simplices), check the
# extracted meshes, and print the stats (diamond bytes against explicit).
#
# Environment:
#   DIAMESH  the diamesh binary      (default: build/bin/diamesh, else PATH)
#   SERVER   the server HOST:PORT    (default: 127.0.0.1:50051)
#   OUT      the output directory    (default: demo-out)
# Used by scripts/demo.sh and by the compose client service.
set -euo pipefail
DIAMESH=${DIAMESH:-}
if [[ -z "$DIAMESH" ]]; then
  if [[ -x build/bin/diamesh ]]; then DIAMESH=build/bin/diamesh; else DIAMESH=diamesh; fi
fi
SERVER=${SERVER:-127.0.0.1:50051}
OUT=${OUT:-demo-out}
mkdir -p "$OUT"
dm() { "$DIAMESH" "$@" --server "$SERVER"; }

echo "== server health"
dm health

# A rerun on the same data directory starts from scratch: drop the demo's
# meshes if they exist (NOT_FOUND is fine).
for m in demo-octree demo-diamonds demo-moving; do
  dm delete --name "$m" >/dev/null 2>&1 || true
done

echo "== an octree (CUBES) around a sphere, stored as diamonds and explicitly"
dm create --name demo-octree --dim 3 --max-level 7 --kind cubes --storage both --field sphere
echo "-- refine until the interpolation error is below 0.5% of the range"
dm refine --name demo-octree --error 0.005 --relative
echo "-- then a few streamed point and box refinements"
dm refine --name demo-octree \
  --point 0.5,0.5,0.1 --point 0.9,0.5,0.5 --level 7 \
  --box 0.0,0.0,0.0,0.25,0.25,0.25 --level 5

echo "== a hierarchy of diamonds (DIAMONDS) on the same field"
dm create --name demo-diamonds --dim 3 --max-level 7 --kind diamonds --storage both --field sphere
dm refine --name demo-diamonds --error 0.005 --relative

echo "== a time-varying volume: a 4D sphere moving over time"
dm create --name demo-moving --dim 4 --max-level 5 --kind diamonds --storage both --field sphere
dm refine --name demo-moving --error 0.02 --relative

echo "== extract, and check every extracted mesh"
dm extract --name demo-octree --out "$OUT/octree.vtu" --values  # the field as point data
dm extract --name demo-octree --out "$OUT/octree.simplices"
"$DIAMESH" check --mesh "$OUT/octree.simplices"
dm extract --name demo-diamonds --out "$OUT/diamonds.vtu" --values
dm extract --name demo-diamonds --out "$OUT/diamonds.simplices" --source explicit
"$DIAMESH" check --mesh "$OUT/diamonds.simplices"
dm extract --name demo-moving --out "$OUT/moving.simplices"
"$DIAMESH" check --mesh "$OUT/moving.simplices"
# The 4D mesh in ParaView: 16 exact slices over t, played as a time series.
dm extract --name demo-moving --out "$OUT/moving.pvd" --series t=16 --values

echo "== stats: diamond bytes against explicit bytes"
for m in demo-octree demo-diamonds demo-moving; do
  dm stats --name "$m" --compact
done
dm list
