#!/usr/bin/env bash
# Builds the diamesh image with podman and runs it for real:
#   1. a local Debian 12 base image (debootstrap --variant=minbase), since
#      no registry can be reached here;
#   2. podman build of deploy/Dockerfile (build stage: apt, Release build,
#      ctest; runtime stage: the two binaries and their libraries);
#   3. a server container on a named volume, port published on loopback;
#   4. a client session from a second container: create (synthetic field),
#      refine, extract, check the extracted mesh, stats;
#   5. the server container removed, a new one started on the same volume,
#      as the StatefulSet runs it (read-only root, a bearer token file):
#      the mesh, its version and its simplices are there; calls without
#      the token fail, health needs none;
#   6. the image's HEALTHCHECK run and seen healthy.
# Everything it makes (containers, volumes, images, the rootfs and podman
# storage) lives under one work directory and one name prefix, and is
# removed on exit, failure included. Prints each step's time.
#
#   bash deploy/test-image.sh            # as root; takes minutes
# Environment:
#   DIAMESH_TEST_CONTEXT=worktree|head   build from the work tree (default)
#                                        or from `git archive HEAD`
#   DIAMESH_TEST_KEEP=1                  keep everything on failure (prints how to remove it)
#   TMPDIR                               where the work directory goes (default /var/tmp)
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
[[ $(id -u) -eq 0 ]] || { echo "test-image.sh: run as root (debootstrap and rootful podman)" >&2; exit 2; }

prefix="dmtest-$$-$(date +%s)"
work=$(mktemp -d "${TMPDIR:-/var/tmp}/diamesh-test-image.XXXXXX")
base="localhost/$prefix-base:bookworm"
image="localhost/$prefix-diamesh:test"
volume="$prefix-data"
network="$prefix-net"
server="$prefix-server"
mesh=demo
status=1

# ---- timings -------------------------------------------------------------
step_names=() step_secs=()
step() {  # step NAME CMD...: runs CMD, records its wall time
  local name=$1 t0=$SECONDS
  shift
  echo "==> $name"
  "$@"
  step_names+=("$name") step_secs+=($((SECONDS - t0)))
  echo "    $name: $((SECONDS - t0)) s"
}
report() {
  echo
  echo "step timings (s):"
  local i
  for i in "${!step_names[@]}"; do printf '  %-44s %5d\n' "${step_names[$i]}" "${step_secs[$i]}"; done
  printf '  %-44s %5d\n' "total" "$SECONDS"
}

# ---- podman, confined to $work ----------------------------------------------
# runc with cgroupfs: crun fails here ("cgroups in hybrid mode not
# supported"). podman's default nofile ulimit is refused here
# ("setrlimit RLIMIT_NOFILE: Operation not permitted"), so set both.
mkdir -p "$work"/{storage,run,tmp,cni,out}
cat > "$work/containers.conf" <<EOF
[containers]
default_ulimits = ["nofile=20000:20000", "nproc=32768:32768"]
[engine]
runtime = "runc"
cgroup_manager = "cgroupfs"
events_logger = "file"
tmp_dir = "$work/tmp"
[network]
network_backend = "cni"
network_config_dir = "$work/cni"
EOF
cat > "$work/storage.conf" <<EOF
[storage]
driver = "overlay"
graphroot = "$work/storage"
runroot = "$work/run"
EOF
export CONTAINERS_CONF="$work/containers.conf" CONTAINERS_STORAGE_CONF="$work/storage.conf"
# buildah's per-RUN directories and image copies go under $work too.
export TMPDIR="$work/tmp"
# What CNI leaves on the host (bridges, IPAM state, iptables chains): what
# is new after the run is ours, and removed.
bridges() { ip -o link show type bridge 2>/dev/null | awk -F': ' '{print $2}' | grep '^cni-podman' || true; }
ipam() { ls /var/lib/cni/networks 2>/dev/null || true; }
chains() { iptables -t "$1" -S 2>/dev/null | awk '$1 == "-N" && $2 ~ /^CNI-/ {print $2}' || true; }
before_bridges=$(bridges) before_ipam=$(ipam) before_filter=$(chains filter) before_nat=$(chains nat)
# State directories podman keeps outside its storage (CNI results, the
# blob-info cache): removed if this run made them.
state_dirs=(/var/lib/cni /var/lib/containers)
new_state_dirs=()
for d in "${state_dirs[@]}"; do [[ -e $d ]] || new_state_dirs+=("$d"); done
new() { grep -vxF -f <(printf '%s\n' "$1") <<<"$2" | grep . || true; }
remove_new_network_state() {
  local b c t
  for b in $(new "$before_bridges" "$(bridges)"); do ip link delete "$b" 2>/dev/null || true; done
  for b in $(new "$before_ipam" "$(ipam)"); do rm -rf "/var/lib/cni/networks/$b"; done
  for b in "${new_state_dirs[@]}"; do rm -rf "$b"; done
  for t in filter nat; do
    local before=before_$t
    for c in $(new "${!before}" "$(chains $t)"); do
      # Drop the rules that jump to it, then the chain.
      { iptables -t "$t" -S | grep -- "-j $c\b" || true; } | sed 's/^-A/-D/' |
        while read -r rule; do eval "iptables -t $t $rule" 2>/dev/null || true; done
    done
    for c in $(new "${!before}" "$(chains $t)"); do iptables -t "$t" -F "$c" 2>/dev/null || true; done
    for c in $(new "${!before}" "$(chains $t)"); do iptables -t "$t" -X "$c" 2>/dev/null || true; done
  done
}

cleanup() {
  local rc=$?
  # Best effort from here on: one thing that cannot be removed must not
  # stop the rest (errexit and pipefail ended an earlier cleanup half-way).
  set +e +o pipefail
  [[ $status -eq 0 || $rc -ne 0 ]] || rc=1
  if [[ $rc -ne 0 && "${DIAMESH_TEST_KEEP:-0}" == 1 ]]; then
    echo "test-image.sh: FAILED; kept $work (CONTAINERS_CONF=$work/containers.conf CONTAINERS_STORAGE_CONF=$work/storage.conf)"
    report
    exit "$rc"
  fi
  local t0=$SECONDS
  echo "==> cleanup"
  podman ps -a --format '{{.Names}}' 2>/dev/null | grep "^$prefix-" | xargs -r podman rm -f -t 5 >/dev/null 2>&1 || true
  podman volume ls --format '{{.Name}}' 2>/dev/null | grep "^$prefix-" | xargs -r podman volume rm -f >/dev/null 2>&1 || true
  podman network rm -f "$network" >/dev/null 2>&1 || true
  # The storage is this run's alone: every image in it is ours (the
  # final one, the base and the build stage's layers).
  podman rmi -a -f >/dev/null 2>&1 || true
  findmnt -rn -o TARGET 2>/dev/null | grep "^$work" | sort -r | xargs -r umount -l 2>/dev/null || true
  rm -rf "$work"
  remove_new_network_state
  step_names+=("cleanup") step_secs+=($((SECONDS - t0)))
  report
  [[ $rc -eq 0 ]] && echo "test-image.sh: PASSED" || echo "test-image.sh: FAILED (exit $rc)"
  exit "$rc"
}
trap cleanup EXIT

# ---- steps ------------------------------------------------------------------
install_tools() {
  local need=() p
  for p in podman runc debootstrap containernetworking-plugins iptables; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
  done
  if ((${#need[@]})); then
    echo "installing: ${need[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
  fi
  podman --version
}

make_base() {
  # The host's Debian mirror (and -updates, -security), so that the image
  # gets what the host can reach.
  local sources=/etc/apt/sources.list.d/debian.sources mirror=""
  [[ -f $sources ]] && mirror=$(awk '/^URIs:/ {print $2; exit}' "$sources")
  debootstrap --variant=minbase bookworm "$work/rootfs" $mirror > "$work/debootstrap.log" 2>&1 ||
    { tail -20 "$work/debootstrap.log"; return 1; }
  if [[ -f $sources ]]; then
    cp "$sources" "$work/rootfs/etc/apt/sources.list.d/debian.sources"
    rm -f "$work/rootfs/etc/apt/sources.list"
  fi
  rm -rf "$work/rootfs/var/cache/apt/archives/"*.deb "$work/rootfs/var/lib/apt/lists/"* \
         "$work/rootfs/etc/resolv.conf" "$work/rootfs/etc/hostname"
  tar -C "$work/rootfs" -c . | podman import --change 'CMD ["/bin/bash"]' - "$base" >/dev/null
  rm -rf "$work/rootfs"
  podman image ls "$base"
}

build_image() {
  local context=$repo
  if [[ "${DIAMESH_TEST_CONTEXT:-worktree}" == head ]]; then
    context="$work/src"
    mkdir -p "$context"
    git -C "$repo" archive HEAD | tar -x -C "$context"
  fi
  # --format docker: the OCI format has no HEALTHCHECK. --network host: no
  # CNI set-up per RUN (buildah 1.28 left its iptables rules and address
  # behind here when a RUN failed); the tests use loopback ports the
  # kernel picks, so they collide with nothing.
  podman build --format docker --network host --build-arg BASE_IMAGE="$base" -f "$context/deploy/Dockerfile" \
    -t "$image" "$context" > "$work/build.log" 2>&1 || { tail -60 "$work/build.log"; return 1; }
  # (podman build stopped by a signal exits 0, so look for the image.)
  podman image exists "$image" || { tail -20 "$work/build.log"; echo "no image $image"; return 1; }
  grep -E "tests passed|tests failed|Total Test time" "$work/build.log" || true
  grep -A20 '^built against' "$work/build.log" | grep '^built against' | tr '\n' ';' | sed 's/built against //g; s/;$/\n/' || true
  podman image ls "$image"
}

check_image() {
  local user health
  user=$(podman image inspect --format '{{.Config.User}}' "$image")
  health=$(podman image inspect --format '{{json .Config.Healthcheck}}' "$image")
  echo "user: $user; volumes: $(podman image inspect --format '{{json .Config.Volumes}}' "$image");" \
       "ports: $(podman image inspect --format '{{json .Config.ExposedPorts}}' "$image")"
  echo "healthcheck: $health"
  [[ $user == 10001:10001 ]] || { echo "the image runs as '$user', not the diamesh user"; return 1; }
  [[ $health == *'"health"'* ]] || { echo "no HEALTHCHECK with diamesh health"; return 1; }
  # Only the two binaries under /usr/local/bin, and no compiler.
  podman run --rm --no-healthcheck --network none --entrypoint /bin/sh "$image" -c \
    'ls /usr/local/bin; ! command -v g++ && ! command -v cmake && echo "no build tools"'
}

# podman arms a container's periodic health check with a systemd timer;
# there is no systemd here, so it says so on every start, stop and rm of
# the server (check_health runs the image's check by hand instead).
no_timer_noise() { "$@" 2> >(grep -v 'unable to get systemd connection' >&2); }

# podman's port for the server's 50051 on loopback, e.g. 127.0.0.1:43125
server_address() { podman port "$server" 50051/tcp | head -n1; }

start_server() {  # start_server [podman run flags...] IMAGE [diameshd flags...]
  no_timer_noise podman run -d --name "$server" --network "$network" -v "$volume:/data" \
    -p 127.0.0.1::50051 "$@" >/dev/null
  local addr i
  addr=$(server_address)
  for i in $(seq 1 60); do
    client health --server "$addr" --timeout 2 >/dev/null 2>&1 && { echo "serving on $addr"; return 0; }
    sleep 1
  done
  podman logs "$server" | tail -20
  return 1
}

# The image's own diamesh, in a second container on the host's network, so
# that it reaches the server through the published port.
client() {
  podman run --rm --network host --no-healthcheck -v "$work/out:/out" -v "$work/token:/token:ro" --entrypoint /usr/local/bin/diamesh "$image" "$@"
}

first_server() {
  podman network create "$network" >/dev/null
  podman volume create "$volume" >/dev/null
  chown 10001:10001 "$work/out"
  head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' > "$work/token"
  chmod 0444 "$work/token"
  start_server "$image"
}

session() {
  local s
  s=$(server_address)
  client create --server "$s" --name "$mesh" --dim 3 --max-level 6 --kind diamonds --field sphere
  client refine --server "$s" --name "$mesh" --error 0.01 --quiet
  client extract --server "$s" --name "$mesh" --out /out/before.simplices
  client extract --server "$s" --name "$mesh" --out /out/before.vtu
  client check --mesh /out/before.simplices
  client stats --server "$s" --name "$mesh" --json | tee "$work/stats-before.json"
  client list --server "$s" | tee "$work/list-before.txt"
  echo "server log lines: $(podman logs "$server" 2>&1 | grep -c 'rpc=')"
  podman logs "$server" 2>&1 | grep 'rpc=' | tail -3
  podman stats --no-stream --format 'server memory: {{.MemUsage}}' "$server" || true
}

restart_on_volume() {
  no_timer_noise podman stop -t 10 "$server" >/dev/null
  podman logs "$server" 2>&1 | tail -2
  no_timer_noise podman rm "$server" >/dev/null
  # As deploy/k8s runs it: a read-only root (diameshd writes only under
  # /data) and the token as a read-only file.
  start_server --read-only -v "$work/token:/etc/diamesh/auth/token:ro" "$image" \
    --listen=0.0.0.0:50051 --data-dir=/data --auth-token-file=/etc/diamesh/auth/token
  podman logs "$server" 2>&1 | grep 'event=listening'
}

check_persisted() {
  local s
  s=$(server_address)
  if client list --server "$s" > "$work/list-noauth.txt" 2>&1; then
    echo "list without the token succeeded"; return 1
  fi
  echo "without the token: $(tail -n1 "$work/list-noauth.txt")"
  client list --server "$s" --token-file /token | tee "$work/list-after.txt"
  client stats --server "$s" --token-file /token --name "$mesh" --json | tee "$work/stats-after.json"
  client extract --server "$s" --token-file /token --name "$mesh" --out /out/after.simplices
  client check --mesh /out/after.simplices >/dev/null
  grep -q "^$mesh: " "$work/list-after.txt" || { echo "mesh $mesh is gone"; return 1; }
  # The list line has the version and every count; bytes on disk move
  # from memtables to SST files when the database reopens, so not those.
  diff "$work/list-before.txt" "$work/list-after.txt" ||
    { echo "the mesh's version or counts changed across the restart"; return 1; }
  cmp "$work/out/before.simplices" "$work/out/after.simplices"
  echo "same mesh, version $(grep -o '"version": [0-9]*' "$work/stats-after.json" | grep -o '[0-9]*$'), byte-identical extraction after the restart"
}

health_status() {
  podman inspect --format '{{.State.Health.Status}}' "$server" 2>/dev/null ||
    podman inspect --format '{{.State.Healthcheck.Status}}' "$server"
}
check_health() {
  echo "before: $(health_status)"
  podman healthcheck run "$server"
  local st
  st=$(health_status)
  echo "after podman healthcheck run: $st"
  [[ $st == healthy ]]
}

main() {
  step "install podman, runc, debootstrap" install_tools
  step "base image (debootstrap minbase)" make_base
  step "podman build (apt, build, ctest, runtime)" build_image
  step "image metadata and contents" check_image
  step "server on a named volume" first_server
  step "client session (create..check, stats)" session
  step "restart: same volume, read-only, token" restart_on_volume
  step "mesh and version persisted, auth" check_persisted
  step "healthcheck healthy (no token)" check_health
  status=0
}
# One line, read whole before it runs: editing this file mid-run is safe.
main "$@"; exit
