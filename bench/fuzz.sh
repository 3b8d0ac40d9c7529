#!/usr/bin/env bash
# bench/fuzz.sh [SECONDS] [BUILD]: a long libFuzzer run of every parser target (default 600 s
# each, one after another), with executions, speed, corpus and crashes per target. Inputs that
# crash are copied to fuzz/<name>-crash-*: reduce them and move them to fuzz/regressions/<name>/.
set -u
seconds=${1:-600} build=${2:-build}
src=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
/usr/bin/python3 "$src/fuzz/seeds.py" "$work/seeds"
printf '%-14s %12s %10s %8s %8s\n' target executions exec/s corpus crashes
for name in pickle geopackage pcd scene_filter config blobs; do
  mkdir -p "$work/$name"
  cp "$work/seeds/$name"/* "$work/$name/"
  (cd "$work" && "$src/$build/fuzz_$name" -max_total_time="$seconds" -seed=1 -max_len=8192 -print_final_stats=1 \
     "$name" >"$work/$name.log" 2>&1)
  runs=$(grep -oP '^stat::number_of_executed_units:\s*\K\d+' "$work/$name.log" | tail -1)
  crashes=$(ls "$work"/crash-* 2>/dev/null | wc -l)
  for f in "$work"/crash-*; do [ -e "$f" ] && mv "$f" "$src/fuzz/$name-$(basename "$f")"; done
  printf '%-14s %12s %10s %8s %8s\n' "$name" "${runs:-?}" "$(( ${runs:-0} / seconds ))" "$(ls "$work/$name" | wc -l)" "$crashes"
done
