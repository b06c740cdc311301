#!/usr/bin/env bash
# raystage against Mitsuba 3 (llvm_ad_rgb and scalar_rgb) on the path-traced scenes, same
# machine, one run: time and relMSE at a range of spp against one shared reference, the
# efficiency ratios and a log-log plot per scene (target/bench-vs-mitsuba/SCENE/*.svg).
#   bash tools/bench-vs-mitsuba.sh [SCENE.xml...]     (default: scenes/pbr/*.xml)
# Needs the reference venv: bash ../shared/tools/reftools/setup.sh (PY overrides its python).
# Options for the Python driver go in BENCH_ARGS, e.g. BENCH_ARGS="--spp 16,64 --ref-spp 1024".
set -euo pipefail
cd "$(dirname "$0")/.."
py=${PY:-$HOME/.cache/raystage-reftools/bin/python}
if ! "$py" -c "import mitsuba" 2>/dev/null; then
  echo "no Mitsuba 3 in $py: run bash ../shared/tools/reftools/setup.sh first (or set PY)" >&2
  exit 1
fi
cargo build --release --bin raystage -q
if [ $# -eq 0 ]; then set -- scenes/pbr/*.xml; fi
# shellcheck disable=SC2086 # BENCH_ARGS is a list of words
"$py" tools/bench_vs_mitsuba.py --raystage target/release/raystage ${BENCH_ARGS:-} "$@"
