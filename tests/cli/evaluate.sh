#!/usr/bin/env bash
# sgdrive evaluate end to end on a tiny generated world: NAVSIM's CSV columns, one row per scene in
# token order, identical with 1 and 2 threads, the JSON summary beside it, and clear errors.
set -eu
sgdrive=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/mini_world.bash"
make_mini_world "$sgdrive" 11 "$tmp/mini.sqlite"
split=test
[ -n "$("$sgdrive" info --data "$tmp/mini.sqlite" --list test | head -n 1)" ] || split=train
for agent in human constant_velocity; do
  "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent $agent --out "$tmp/$agent-1.csv" --threads 1
  "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent $agent --out "$tmp/$agent-2.csv" --threads 2 >/dev/null
  cmp "$tmp/$agent-1.csv" "$tmp/$agent-2.csv"
  header=$(head -n 1 "$tmp/$agent-1.csv")
  [ "$header" = "token,valid,no_at_fault_collisions,drivable_area_compliance,driving_direction_compliance,ego_progress,time_to_collision_within_bound,comfort,score,pdm_reference" ]
  # One row per scene, in the data set's token order.
  diff <(tail -n +2 "$tmp/$agent-1.csv" | cut -d, -f1) <("$sgdrive" info --data "$tmp/mini.sqlite" --list $split)
  [ -f "$tmp/$agent-1.json" ]
  grep -q '"score"' "$tmp/$agent-1.json"
  grep -q "\"agent\": \"$agent\"" "$tmp/$agent-1.json"
done
# The human drives the log: every scene valid; scores within [0, 1].
awk -F, 'NR > 1 && ($2 != "True" || $9 < 0 || $9 > 1) { bad = 1 } END { exit bad }' "$tmp/human-1.csv"
if "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent nobody --out "$tmp/x.csv" 2>"$tmp/err"; then
  echo "unknown agent accepted"; exit 1
fi
grep -q nobody "$tmp/err"
if "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split nosuch --agent human --out "$tmp/x.csv" 2>"$tmp/err"; then
  echo "unknown split accepted"; exit 1
fi
grep -q nosuch "$tmp/err"
[ ! -e "$tmp/x.csv" ]
