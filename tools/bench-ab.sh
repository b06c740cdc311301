#!/usr/bin/env bash
# Paired timing of two raystage binaries on one scene, for machines whose speed drifts:
#   bash tools/bench-ab.sh OLD_BINARY NEW_BINARY [scene] [threads] [pairs]
# Each pair renders the scene with OLD, then with NEW (end to end, parse to written file,
# `date +%s%N` around each); the report gives each binary's minimum and median and the
# median of the per-pair ratios NEW/OLD, with how many pairs NEW won. A drift of the
# machine's speed moves both halves of a pair alike, so the ratio keeps its meaning when
# single medians do not. Defaults: scenes/legacy/scene3.nic, 2 threads, 20 pairs. Extra
# render options go in RENDER_ARGS, e.g. RENDER_ARGS="--stats-json /dev/null" (which also
# turns on the error estimate, as a render with its summary does).
set -euo pipefail
cd "$(dirname "$0")/.."
old=${1:?old binary}
new=${2:?new binary}
scene=${3:-scenes/legacy/scene3.nic}
threads=${4:-2}
pairs=${5:-20}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
time_ms() {
  local t0 t1
  t0=$(date +%s%N)
  # shellcheck disable=SC2086 # RENDER_ARGS is a list of words
  "$1" render "$scene" -o "$out/x.ppm" --threads "$threads" -q ${RENDER_ARGS:-}
  t1=$(date +%s%N)
  echo $(((t1 - t0) / 1000))
}
for _ in $(seq "$pairs"); do
  echo "$(time_ms "$old") $(time_ms "$new")"
done | awk -v scene="$scene" -v threads="$threads" '
  { a[NR] = $1 / 1000; b[NR] = $2 / 1000; r[NR] = $2 / $1; if ($2 < $1) won++ }
  function median(x, n,   i, j, t, y) {
    for (i = 1; i <= n; i++) y[i] = x[i]
    for (i = 2; i <= n; i++) for (j = i; j > 1 && y[j - 1] > y[j]; j--) { t = y[j]; y[j] = y[j - 1]; y[j - 1] = t }
    return n % 2 ? y[(n + 1) / 2] : (y[n / 2] + y[n / 2 + 1]) / 2
  }
  function minimum(x, n,   i, m) { m = x[1]; for (i = 2; i <= n; i++) if (x[i] < m) m = x[i]; return m }
  END {
    printf "%s, %d threads, %d pairs\n", scene, threads, NR
    printf "old: min %.1f ms, median %.1f ms\n", minimum(a, NR), median(a, NR)
    printf "new: min %.1f ms, median %.1f ms\n", minimum(b, NR), median(b, NR)
    printf "new/old per pair: median %.3f; new faster in %d of %d pairs\n", median(r, NR), won, NR
  }'
