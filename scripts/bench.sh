#!/usr/bin/env bash
# Builds the benchmarks (Release, build-bench/) and runs each one's headline
# mode, then prints the figures that docs/performance.md reports, one block
# per benchmark. Every figure is a ratio against a baseline measured in the
# same run, or a rate next to its goal (PASS/FAIL), as the benchmark prints it.
#
#   bash scripts/bench.sh [--quick] [--instructions] [--no-build] [BENCH ...]
#
#   BENCH           any of: balance triangulate encoding pipeline service extract
#                   latency memory files python (default: all ten, in that order;
#                   about 25 minutes on two cores, plus the first build).
#                   latency (refine_latency_bench: meshes of 10^6, 10^7 and
#                   10^8 tetrahedra) takes about 4 minutes of them, and
#                   diameshd peaks at about 5 GB of RSS while it builds the
#                   10^8 one; memory (memory_bench: 10 meshes of 10^7
#                   tetrahedra under --cache-bytes) about 5 minutes; files
#                   (file_output_bench: triangulate processes per output
#                   format, 2x10^7 tetrahedra) about 1 minute; python
#                   (python/bench.py: the package against the C++ call and
#                   the raw stream, 2x10^7 tetrahedra) about 2 minutes
#   --quick         the benchmarks' smoke sizes (seconds; the figures mean
#                   little, the goals are set for the full sizes)
#   --instructions  also count Triangulator::Run's instructions per cube
#                   under callgrind (scripts/triangulate-instructions.sh,
#                   tiles family: about 8 more minutes)
#   --no-build      use build-bench/ as it is
#
# Full outputs go to bench-out/NAME.txt; the summary is printed at the end
# and written to bench-out/summary.txt. Run it on a machine that is
# otherwise idle: the wall-clock figures move with other load.
set -euo pipefail
cd "$(dirname "$0")/.."

quick=() instructions=0 build=1 benches=()
for a in "$@"; do
  case "$a" in
    --quick) quick=(--quick) ;;
    --instructions) instructions=1 ;;
    --no-build) build=0 ;;
    balance|triangulate|encoding|pipeline|service|extract|latency|memory|files|python) benches+=("$a") ;;
    -h|--help) sed -n '2,25p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "bench.sh: unknown argument '$a' (see --help)" >&2; exit 2 ;;
  esac
done
((${#benches[@]})) || benches=(balance triangulate encoding pipeline service extract latency memory files python)

if ((build)); then
  scripts/install-deps.sh --bench
  cmake -S . -B build-bench -G Ninja -DCMAKE_BUILD_TYPE=Release -DDIAMESH_BENCHMARKS=ON
  cmake --build build-bench -j "$(nproc)"
fi
bin=build-bench/bin
out=bench-out
mkdir -p "$out"

# The lines of a benchmark's output that carry its headline figures; the
# scaling families' header lines are kept so that each max/min is labelled.
headline() {
  case "$1" in
    balance) grep -E 'throughput ratio|^identical|SKIPPED|rounds over all sizes|wall time per cube' ;;
    triangulate) grep -E '^[34]D sphere|cell_data=false:|warm \(Triangulator|ratio CGAL|SKIPPED|rounds over all sizes|wall time per cube' ;;
    encoding) grep -E 'sphere octree level|in memory  |serialized|decode whole|key ranges|targets' ;;
    pipeline) grep -E '^pipeline_bench|whole pipeline|Sigma_p build time' ;;
    service) grep -E '^(sphere|torus): [0-9]+ simplices|explicit/diamond =|Extract as|diamonds/explicit throughput|ExtractToMesh|restarted diameshd|^  Refine|goals:' ;;
    extract) grep -E '^extract_bench|max/min per simplex' ;;
    latency) grep -E '^  sphere_l[0-9]+: level|fdatasync|^  (mesh|sphere_l[0-9]+) .*\||per tetrahedron|^    sphere_l[0-9]+ .* tets:|goal:' ;;
    memory) grep -E '^memory_bench|stored:|^[A-Z][a-z]+:|start until|steady|^(PASS|FAIL)' ;;
    files) grep -E '^diamesh triangulate|^output|^\.|^goal' ;;
    python) grep -E '^triangulate:|^extract:|ratio' ;;
  esac
}

exe_of() {  # NAME: the benchmark's executable
  case "$1" in
    latency) echo refine_latency_bench ;;
    memory) echo memory_bench ;;
    files) echo file_output_bench ;;
    python) echo python/bench.py ;;
    *) echo "$1_bench" ;;
  esac
}

run() {  # NAME ARGS...: runs NAME's benchmark, its output in bench-out/NAME.txt
  local name=$1
  shift
  local exe=$bin/$(exe_of "$name")
  local cmd=("$exe")
  if [[ $name == python ]]; then  # the package of build-bench, its binaries
    exe=build-bench/python/diamesh/__init__.py
    cmd=(env PYTHONPATH=build-bench/python /usr/bin/python3 python/bench.py
         --diamesh "$bin/diamesh" --diameshd "$bin/diameshd")
  fi
  [[ -e $exe ]] || { echo "$exe is missing: build without --no-build" >&2; exit 2; }
  echo "== $name: ${cmd[*]} $* (full output: $out/$name.txt)"
  local t0=$SECONDS
  "${cmd[@]}" "$@" >"$out/$name.txt"
  echo "   done in $((SECONDS - t0)) s"
}

for b in "${benches[@]}"; do
  case "$b" in
    # p4est comparison (sphere level 10) and scaling, both families.
    balance) run balance "${quick[@]}" ;;
    # Throughput 3D and 4D, CGAL comparison, scaling.
    triangulate) run triangulate "${quick[@]}" ;;
    # Sizes and decode speed, 2D to 4D.
    encoding) run encoding "${quick[@]}" ;;
    # The Section 6 pipeline on Marschner-Lobb (the default field).
    pipeline) run pipeline "${quick[@]}" ;;
    # diameshd on loopback: bytes on disk, Extract, Refine latency.
    service) run service "${quick[@]}" ;;
    # ExtractToMesh's client time and peak memory per simplex, 2e5 to 1.3e7.
    extract) run extract "${quick[@]}" ;;
    # Single refine_point / refine_diamond latency, warm and cold, on
    # 10^6 to 10^8 tetrahedra, and the server's RSS per tetrahedron.
    latency) run latency "${quick[@]}" ;;
    # Steady RSS of 10 meshes of 10^7 tetrahedra under --cache-bytes.
    memory) run memory "${quick[@]}" ;;
    # Whole triangulate processes against their algorithm time, per format.
    files) run files "${quick[@]}" ;;
    # The Python package: triangulate against the C++ call, extract rates.
    python) run python "${quick[@]}" ;;
  esac
done
if ((instructions)); then
  echo "== instructions: scripts/triangulate-instructions.sh tiles"
  scripts/triangulate-instructions.sh tiles >"$out/instructions.txt"
fi

{
  echo
  echo "==================== summary ===================="
  for b in "${benches[@]}"; do
    echo "-- $b ($(exe_of "$b") ${quick[*]})"
    headline "$b" <"$out/$b.txt" |
      sed -e 's/^ */  /' -e 's/: [0-9]* rounds over all sizes.*/:/' || true
  done
  if ((instructions)); then
    echo "-- instructions (scripts/triangulate-instructions.sh tiles)"
    sed 's/^/  /' "$out/instructions.txt"
  fi
} | tee "$out/summary.txt"
