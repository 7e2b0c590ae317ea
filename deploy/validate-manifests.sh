#!/usr/bin/env bash
# Validates deploy/compose.yaml and deploy/k8s/ offline, with tools from
# Debian's packages and npm (installed when missing: yamllint and
# docker-compose with apt, the npm ones under deploy/.tools, which git
# ignores). No cluster and no container engine are needed. Checks:
#   1. YAML: yamllint (syntax, duplicate keys, indentation) on every file;
#   2. compose: docker-compose 1.29 `config` (its Compose schema, variable
#      interpolation, the merge keys, depends_on conditions);
#   3. kustomize: `kubectl kustomize` renders deploy/k8s (with a dummy
#      token for the secretGenerator), if kubectl is installed;
#   4. Kubernetes schema: every object, rendered and as the plain files for
#      `kubectl apply -f`, against kubernetes-models' OpenAPI validators
#      (types, required fields, enums);
#   5. field names: the same objects as TypeScript object literals typed
#      with kubernetes-types, so tsc rejects unknown or misspelt fields;
#   6. references: labels and selectors, the governing Service, ConfigMap
#      and Secret names, volume mounts, $(VAR)s in args, probe and Service
#      ports, requests with limits;
#   7. diameshd flags: every --flag= in the StatefulSet, the compose file
#      and the Dockerfile's CMD is one that diameshd --help lists (if a
#      built diameshd is found).
#   bash deploy/validate-manifests.sh
set -euo pipefail
deploy=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
tools=${DIAMESH_TOOLS_DIR:-$deploy/.tools}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp" "$tools/work.$$"' EXIT
failed=0
section() { echo; echo "== $*"; }
result() { if [[ $1 -eq 0 ]]; then echo "ok: $2"; else echo "FAILED: $2"; failed=1; fi; }

apt_install() {  # apt_install COMMAND PACKAGE
  command -v "$1" >/dev/null && return 0
  [[ $(id -u) -eq 0 ]] || { echo "$1 is missing: apt-get install $2"; return 1; }
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$2" >/dev/null
}

section "1. yamllint"
apt_install yamllint yamllint
rc=0
yamllint -s -d '{extends: default, rules: {line-length: {max: 120}, document-start: disable,
                 truthy: {check-keys: false}}}' "$deploy/compose.yaml" "$deploy"/k8s/*.yaml || rc=$?
result $rc "yamllint: compose.yaml $(cd "$deploy" && echo k8s/*.yaml)"

section "2. compose"
apt_install docker-compose docker-compose
rc=0
docker-compose -p diamesh -f "$deploy/compose.yaml" config -q || rc=$?
result $rc "docker-compose $(docker-compose version --short) config: compose.yaml"

section "3. kustomize"
mkdir -p "$tmp/k8s"
cp "$deploy"/k8s/*.yaml "$tmp/k8s/"
echo dummy-token > "$tmp/k8s/token"
if command -v kubectl >/dev/null; then
  rc=0
  kubectl kustomize "$tmp/k8s" > "$tmp/rendered.yaml" || rc=$?
  result $rc "kubectl kustomize deploy/k8s ($(kubectl version --client 2>/dev/null | grep -i kustomize || echo kustomize))"
else
  # Without kubectl: the kustomization's resources, and the Secret its
  # secretGenerator would make.
  echo "kubectl not installed: rendering the kustomization's resources by hand"
  for f in $(awk '/^resources:/ {r=1; next} /^[^ ]/ {r=0} r && /^ *- / {print $2}' "$deploy/k8s/kustomization.yaml"); do
    cat "$tmp/k8s/$f"; echo "---"
  done > "$tmp/rendered.yaml"
  printf 'apiVersion: v1\nkind: Secret\nmetadata:\n  name: diamesh-auth\ntype: Opaque\ndata:\n  token: ZHVtbXk=\n' >> "$tmp/rendered.yaml"
fi
grep -E '^kind:' "$tmp/rendered.yaml" | sort | uniq -c

section "4-6. Kubernetes schema, field names, references"
# Pinned: the schema versions checked against are part of the result.
npm_pkgs=(kubernetes-models@5.1.0 kubernetes-types@1.30.0 typescript@5.9.3 yaml@2.9.1)
if [[ ! -f "$tools/.installed" ]] || [[ "$(cat "$tools/.installed")" != "${npm_pkgs[*]}" ]]; then
  mkdir -p "$tools"
  (cd "$tools" && echo '{"name": "diamesh-deploy-tools", "private": true}' > package.json && npm install --no-audit --no-fund --loglevel=error "${npm_pkgs[@]}")
  echo "${npm_pkgs[*]}" > "$tools/.installed"
fi
cp "$deploy/validate-manifests.mjs" "$tools/"
mkdir -p "$tools/work.$$"
echo "-- rendered by kustomize (kubectl apply -k):"
rc=0
node "$tools/validate-manifests.mjs" "$tools/work.$$" "$tmp/rendered.yaml" || rc=$?
result $rc "deploy/k8s as kustomize renders it (${npm_pkgs[*]})"
# kubectl apply -f: the plain files, with the Secret made by kubectl create secret.
printf 'apiVersion: v1\nkind: Secret\nmetadata:\n  name: diamesh-auth\ntype: Opaque\nstringData:\n  token: dummy\n' \
  > "$tmp/secret.yaml"
echo "-- the plain files (kubectl apply -f):"
rc=0
node "$tools/validate-manifests.mjs" "$tools/work.$$" "$deploy/k8s/configmap.yaml" "$deploy/k8s/service.yaml" \
  "$deploy/k8s/statefulset.yaml" "$tmp/secret.yaml" > "$tmp/plain.log" || rc=$?
tail -n1 "$tmp/plain.log"
[[ $rc -eq 0 ]] || cat "$tmp/plain.log"
result $rc "deploy/k8s/{configmap,service,statefulset}.yaml as plain files"

section "7. diameshd flags"
diameshd=${DIAMESHD:-}
if [[ -z $diameshd ]]; then
  for d in "$deploy"/../build*/bin/diameshd; do [[ -x $d ]] && diameshd=$d && break; done
fi
if [[ -n $diameshd ]]; then
  "$diameshd" --help > "$tmp/help.txt"
  rc=0
  # The server's flags: --x= in the StatefulSet, compose file and the
  # Dockerfile's CMD (the HEALTHCHECK's --interval= are podman's).
  for flag in $( { cat "$deploy/k8s/statefulset.yaml" "$deploy/compose.yaml"; grep '^CMD' "$deploy/Dockerfile"; } |
                grep -oE -- '--[a-z_]+=' | sort -u | tr -d '='); do
    if grep -qE -- "^ *$flag( |$)" "$tmp/help.txt"; then echo "ok: $flag"; else echo "unknown flag: $flag"; rc=1; fi
  done
  result $rc "the diameshd flags in the manifests ($diameshd)"
else
  echo "skipped: no built diameshd (set DIAMESHD=PATH)"
fi

echo
if [[ $failed -eq 0 ]]; then echo "validate-manifests.sh: all checks passed"; else echo "validate-manifests.sh: FAILED"; fi
exit $failed
