#!/usr/bin/env bash
# Runs README.md's quick-start blocks as scripts, each twice in a row (a
# rerun must work as well as the first run), in a scratch directory: the
# two sh blocks, and the Python one with the package of the build tree
# (BIN_DIR/../python) when it was built.
#   readme_quick_start_test.sh README BIN_DIR SCRATCH
# The server block's diameshd gets a free port instead of 50051, and its
# diamesh calls --server for it (a wrapper in place of build/bin/diamesh).
set -euo pipefail
readme=$1 bin=$2 scratch=$3
rm -rf "$scratch" && mkdir -p "$scratch/bin"
block() {  # the block of language ${2:-sh} under the heading $1
  awk -v h="## $1" -v lang="${2:-sh}" '$0 == h {on=1; next} on && $0 == "```" lang {inside=1; next}
                    inside && /^```/ {exit} inside {print}' "$readme"
}
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
ln -s "$bin/diameshd" "$scratch/bin/diameshd"
cat > "$scratch/bin/diamesh" <<WRAP
#!/usr/bin/env bash
case "\$1" in
  create|upload|refine|extract|stats|list|delete|health)
    sub=\$1; shift; exec "$bin/diamesh" "\$sub" --server 127.0.0.1:$port "\$@" ;;
  *) exec "$bin/diamesh" "\$@" ;;
esac
WRAP
chmod +x "$scratch/bin/diamesh"
for name in "Quick start, offline" "Quick start, with the server"; do
  text=$(block "$name")
  [[ -n "$text" ]] || { echo "README.md has no sh block under '## $name'" >&2; exit 1; }
  text=${text//build\/bin\//$scratch\/bin\/}
  text=${text//127.0.0.1:50051/127.0.0.1:$port}
  for run in 1 2; do
    echo "== $name, run $run"
    (cd "$scratch" && bash -euo pipefail -c "$text") > "$scratch/run.log" 2>&1 || {
      cat "$scratch/run.log" >&2
      echo "FAILED: '$name', run $run" >&2
      exit 1
    }
  done
done
python_dir=$(cd "$bin/.." && pwd)/python
if [[ -f "$python_dir/diamesh/__init__.py" ]]; then
  text=$(block "Quick start, Python" python)
  [[ -n "$text" ]] || { echo "README.md has no python block under '## Quick start, Python'" >&2; exit 1; }
  for run in 1 2; do
    echo "== Quick start, Python, run $run"
    (cd "$scratch" && PYTHONPATH="$python_dir" /usr/bin/python3 -c "$text") > "$scratch/run.log" 2>&1 || {
      cat "$scratch/run.log" >&2
      echo "FAILED: 'Quick start, Python', run $run" >&2
      exit 1
    }
  done
  [[ -s "$scratch/sphere.vtu" ]] || { echo "the Python block wrote no sphere.vtu" >&2; exit 1; }
  echo "the three quick-start blocks ran twice"
else
  echo "both quick-start blocks ran twice (the Python package was not built: its block skipped)"
fi
