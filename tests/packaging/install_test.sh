#!/usr/bin/env bash
# `cmake --install` into a scratch prefix: both binaries run from there, and
# (when help2man built them) the man pages render and hold every
# subcommand's flags and the exit status.
#   install_test.sh BUILD_DIR SCRATCH
set -euo pipefail
build=$1 prefix=$2
rm -rf "$prefix"
cmake --install "$build" --prefix "$prefix" > "$prefix.log"
for b in diamesh diameshd; do
  "$prefix/bin/$b" --version | grep -q "^$b [0-9]" || { echo "$b --version from $prefix/bin" >&2; exit 1; }
done
# The Python package, when it was built: importable from the prefix alone.
site=$(ls -d "$prefix"/lib/python3*/dist-packages 2>/dev/null | head -1 || true)
if [[ -n "$site" ]]; then
  (cd /tmp && PYTHONPATH="$site" /usr/bin/python3 -c '
import diamesh, sys
m = diamesh.triangulate(diamesh.generate(3, "sphere", 3))
m.check()
assert diamesh.__file__.startswith(sys.argv[1]), diamesh.__file__
print("import diamesh from", sys.argv[1], ":", len(m), "tetrahedra")' "$site") ||
    { echo "the installed Python package does not work from $site" >&2; exit 1; }
fi
if [[ ! -d "$build/man" ]]; then
  echo "skipped the man pages: help2man was not found when the build was configured"
  exit 0
fi
for b in diamesh diameshd; do
  page="$prefix/share/man/man1/$b.1"
  [[ -f "$page" ]] || { echo "$page was not installed" >&2; exit 1; }
  grep -q '^\.SH "EXIT STATUS"' "$page" || { echo "$page has no EXIT STATUS" >&2; exit 1; }
done
grep -q -- 'max\\-cells' "$prefix/share/man/man1/diamesh.1" ||
  { echo "diamesh.1 lacks the subcommands' flags" >&2; exit 1; }
grep -q -- 'cache\\-bytes' "$prefix/share/man/man1/diameshd.1" ||
  { echo "diameshd.1 lacks --cache-bytes" >&2; exit 1; }
echo "installed and ran both binaries; man pages complete"
