#!/usr/bin/env bash
# Times the legacy scenes end to end (parse to written file) with 1 and 2 threads:
#   bash tools/bench-legacy.sh [runs]
# Prints the median wall time of `runs` runs (default 5) per scene and thread count, and the
# speed-up against the original program's single-threaded times (g++ -O2, this machine kind).
# SCENES="scenes/legacy/scene3.nic ..." times only those of the four scenes; RAYSTAGE=<binary>
# times another build.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-5}
[ -n "${RAYSTAGE:-}" ] || cargo build --release -q
declare -A original=(
  [scenes/legacy/scene3.nic]=1.22 [scenes/legacy/obj.nic]=9.96
  [scenes/legacy/pyramid.nic]=13.06 [scenes/legacy/nineclicks2016/scene1.nic]=27.18)
scenes=${SCENES:-scenes/legacy/scene3.nic scenes/legacy/obj.nic scenes/legacy/pyramid.nic scenes/legacy/nineclicks2016/scene1.nic}
for scene in $scenes; do
  [ -n "${original[$scene]:-}" ] || { echo "not one of the four timed scenes: $scene" >&2; exit 2; }
done
out=$(mktemp -d)
printf '%-42s %8s %8s %9s %9s\n' scene original "1 thr" "2 thr" "speed-up 1/2"
for scene in $scenes; do
  line=$(printf '%-42s %8s' "$scene" "${original[$scene]}")
  ratios=""
  for threads in 1 2; do
    times=()
    for _ in $(seq "$runs"); do
      t0=$(date +%s.%N)
      ${RAYSTAGE:-./target/release/raystage} render "$scene" -o "$out/x.ppm" --threads "$threads" -q
      t1=$(date +%s.%N)
      times+=("$(awk "BEGIN {print $t1 - $t0}")")
    done
    median=$(printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
    line="$line $(printf '%8.3f' "$median")"
    ratios="$ratios$(awk "BEGIN {printf \"%.1fx \", ${original[$scene]} / $median}")"
  done
  echo "$line   $ratios"
done
rm -rf "$out"
