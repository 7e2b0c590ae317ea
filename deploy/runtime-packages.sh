#!/usr/bin/env bash
# Prints the name of every Debian package that ships a shared library the
# given binaries load (their ldd closure), for the runtime stage to install;
# the versions built against go to stderr (the build log). Names, not
# NAME=VERSION: a package name carries its soname, Debian stable keeps a
# name's ABI, and a pinned version can leave the mirror during a long build.
set -euo pipefail
owner() {  # the package owning a library path; bookworm has merged /usr, so try both spellings
  local p=$1 r
  r=$(realpath "$p")
  for cand in "$p" "$r" "${p#/usr}" "/usr$p" "${r#/usr}" "/usr$r"; do
    dpkg-query -S "$cand" 2>/dev/null | head -n1 | cut -d: -f1 && return 0
  done
  echo "runtime-packages.sh: no package owns $p" >&2
  return 1
}
libs=$(ldd "$@" | awk '$2 == "=>" && $3 ~ /^\// {print $3}' | sort -u)
[[ -n "$libs" ]] || { echo "runtime-packages.sh: no shared libraries found" >&2; exit 1; }
pkgs=$(for lib in $libs; do owner "$lib"; done | sort -u)
dpkg-query -W -f 'built against ${Package} ${Version}\n' $pkgs >&2
echo "$pkgs"
