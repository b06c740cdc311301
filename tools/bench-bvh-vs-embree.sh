#!/usr/bin/env bash
# Ray-casting throughput side by side with Embree on the same rays (needs the reference tools:
# `bash ../shared/tools/reftools/setup.sh`, which prints the venv's python):
#   PY=/path/to/venv/bin/python bash tools/bench-bvh-vs-embree.sh [MESH] [RAYDIR]
# RAYSTAGE=<binary> times another build (and skips the cargo build); RAYSTAGE="OLD NEW ..."
# times several builds, interleaved with Embree in every round (old/new comparisons).
# Makes 1M camera and 1M random rays with raybench.py, then for each ray set and thread count
# runs Embree and `raystage bench-rays` three times, interleaved, and compares the hits.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-$HOME/.cache/raystage-reftools/bin/python}
R=${RAYBENCH:-../shared/tools/reftools/raybench.py}
MESH=${1:-scenes/meshes/stanford-bunny.obj}
DIR=${2:-target/rays}
mkdir -p "$DIR"
BIN=${RAYSTAGE:-./target/release/raystage}
[ -n "${RAYSTAGE:-}" ] || cargo build --release -q
for kind in camera random; do
  [ -f "$DIR/$kind.bin" ] || "$PY" "$R" rays "$MESH" --kind "$kind" --n 1000000 --out "$DIR/$kind.bin"
done
uptime
for kind in camera random; do
  for t in 1 2; do
    echo "== $kind rays, $t thread(s)"
    for _ in 1 2 3; do
      "$PY" "$R" embree "$MESH" "$DIR/$kind.bin" --threads "$t" --repeat 5 --hits "$DIR/embree-$kind-$t.bin" | grep -E "build|Mrays"
      for bin in $BIN; do
        echo -n "$bin: "
        "$bin" bench-rays "$MESH" "$DIR/$kind.bin" --threads "$t" --repeat 5 --hits "$DIR/ours-$kind-$t.bin" | grep -E "build|Mrays"
      done
    done
  done
  "$PY" "$R" compare "$DIR/ours-$kind-1.bin" "$DIR/embree-$kind-1.bin"
done
uptime
