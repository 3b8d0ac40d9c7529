#!/usr/bin/env bash
# sgdrive evaluate end to end on a tiny generated world, PDMS and EPDMS: NAVSIM's CSV columns, one
# row per scene in token order, identical with 1 and 2 threads, the JSON summary beside it, EPDMS's
# empty EC cells, PDM-Closed as a privileged agent, both metrics in one run, and clear errors.
set -eu
sgdrive=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/mini_world.bash"
make_mini_world "$sgdrive" 11 "$tmp/mini.sqlite"
split=test
[ -n "$("$sgdrive" info --data "$tmp/mini.sqlite" --list test | head -n 1)" ] || split=train
pdms_header="token,valid,no_at_fault_collisions,drivable_area_compliance,driving_direction_compliance,ego_progress,time_to_collision_within_bound,comfort,score,pdm_reference"
epdms_header="token,valid,no_at_fault_collisions,drivable_area_compliance,driving_direction_compliance,traffic_light_compliance,ego_progress,time_to_collision_within_bound,lane_keeping,history_comfort,two_frame_extended_comfort,pdm_score,score,pdm_reference"
for metric in pdms epdms; do
  for agent in human pdm_closed constant_velocity; do
    run=$tmp/$agent-$metric
    "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent $agent --metric $metric --out "$run-1.csv" --threads 1
    "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent $agent --metric $metric --out "$run-2.csv" --threads 2 >/dev/null
    cmp "$run-1.csv" "$run-2.csv"
    header=${metric}_header
    [ "$(head -n 1 "$run-1.csv")" = "${!header}" ]
    # One row per scene, in the data set's token order.
    diff <(tail -n +2 "$run-1.csv" | cut -d, -f1) <("$sgdrive" info --data "$tmp/mini.sqlite" --list $split)
    [ -f "$run-1.json" ]
    grep -q '"score"' "$run-1.json"
    grep -q "\"agent\": \"$agent\"" "$run-1.json"
    grep -q "\"metric\": \"$metric\"" "$run-1.json"
  done
done
# The human drives the log and PDM-Closed plans on the map: every scene valid; scores in [0, 1]
# (score: column 9 in PDMS, 13 in EPDMS).
for agent in human pdm_closed; do
  awk -F, 'NR > 1 && ($2 != "True" || $9 < 0 || $9 > 1) { bad = 1 } END { exit bad }' "$tmp/$agent-pdms-1.csv"
  awk -F, 'NR > 1 && ($2 != "True" || $13 < 0 || $13 > 1) { bad = 1 } END { exit bad }' "$tmp/$agent-epdms-1.csv"
done
# PDM-Closed submits its own reference: wherever it neither collides nor leaves the road, its EP
# (column 6) is within 5 % of the reference's progress.
awk -F, 'NR > 1 && $3 == 1 && $4 == 1 && $6 < 0.95 { bad = 1 } END { exit bad }' "$tmp/pdm_closed-pdms-1.csv"
# EPDMS: EC (column 11) couples a frame with the one 0.5 s before it; a log's first scored frame
# has none, so its cell is empty (NaN) and its score is pdm_score (denominator 14, docs/reference/navsim.md §6).
# Every other cell holds 0 or 1.
awk -F, 'NR > 1 && $11 == "" { empty++; if ($12 != $13) bad = 1 }
         NR > 1 && $11 != "" { filled++; if ($11 != 0 && $11 != 1) bad = 1 }
         END { exit bad || empty == 0 || filled == 0 }' "$tmp/human-epdms-1.csv"
# The summary's EC mean skips the empty cells: it is not null when some cells are filled.
grep -q '"two_frame_extended_comfort": [0-9]' "$tmp/human-epdms-1.json"
# Both metrics in one run (the agent plans each scene once): the same CSVs as the separate runs,
# named OUT-pdms.csv and OUT-epdms.csv; a privileged agent too (it plans on each metric's cache).
for agent in constant_velocity pdm_closed; do
  "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent $agent --metric pdms,epdms --out "$tmp/both-$agent.csv" >/dev/null
  cmp "$tmp/both-$agent-pdms.csv" "$tmp/$agent-pdms-1.csv"
  cmp "$tmp/both-$agent-epdms.csv" "$tmp/$agent-epdms-1.csv"
  grep -q '"metric": "epdms"' "$tmp/both-$agent-epdms.json"
done
if "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent human --metric pdms,pdms --out "$tmp/x.csv" 2>"$tmp/err"; then
  echo "a metric named twice accepted"; exit 1
fi
grep -q "named twice" "$tmp/err"
if "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent nobody --out "$tmp/x.csv" 2>"$tmp/err"; then
  echo "unknown agent accepted"; exit 1
fi
grep -q nobody "$tmp/err"
grep -q pdm_closed "$tmp/err"  # the error lists the known agents
if "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split nosuch --agent human --out "$tmp/x.csv" 2>"$tmp/err"; then
  echo "unknown split accepted"; exit 1
fi
grep -q nosuch "$tmp/err"
[ ! -e "$tmp/x.csv" ]

# --agent trajectories: the constant-velocity agent's plans, written out by `sgdrive plan` and fed
# back as a user's file (CSV, one row per pose), score exactly as the agent itself.
traj=$tmp/supplied.csv
echo "token,pose,x,y,heading" >"$traj"
for token in $("$sgdrive" info --data "$tmp/mini.sqlite" --list $split); do
  "$sgdrive" plan --data "$tmp/mini.sqlite" --token "$token" --agent constant_velocity |
    awk -v t="$token" -F'[:,]' '/"heading"/ { h = $2 } /"x"/ { x = $2 } /"y"/ { y = $2; gsub(/ /, "", h); gsub(/ /, "", x); gsub(/ /, "", y); print t "," k++ "," x "," y "," h }' >>"$traj"
done
[ "$(wc -l <"$traj")" -gt 8 ]
"$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent trajectories --trajectories "$traj" --metric pdms,epdms --out "$tmp/supplied.csv.out.csv" >/dev/null
cmp "$tmp/supplied.csv.out-pdms.csv" "$tmp/constant_velocity-pdms-1.csv"
cmp "$tmp/supplied.csv.out-epdms.csv" "$tmp/constant_velocity-epdms-1.csv"
grep -q '"agent": "trajectories"' "$tmp/supplied.csv.out-pdms.json"
# A scene missing from the file, and one with a NaN pose, cannot be scored: an error that counts
# them and gives the reasons, and nothing written; with --allow-invalid they are scored
# valid = False with the reasons logged, and the others keep their scores.
first=$(sed -n 2p "$traj" | cut -d, -f1)
second=$(awk -F, -v f="$first" 'NR > 1 && $1 != f { print $1; exit }' "$traj")
awk -F, -v f="$first" -v s="$second" 'BEGIN { OFS = "," } $1 == f { next } $1 == s && $2 == 3 { $3 = "nan" } { print }' "$traj" >"$tmp/holes.csv"
if "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent trajectories --trajectories "$tmp/holes.csv" --out "$tmp/holes-out.csv" 2>"$tmp/err" >/dev/null; then
  echo "unscored scenes accepted without --allow-invalid"; exit 1
fi
grep -q "2 of $(grep -c . <("$sgdrive" info --data "$tmp/mini.sqlite" --list $split)) scenes of split '$split' could not be scored with pdms (scene" "$tmp/err"
grep -q -- "--allow-invalid" "$tmp/err"
[ "$(wc -l <"$tmp/err")" -eq 1 ] && [ ! -e "$tmp/holes-out.csv" ] && [ ! -e "$tmp/holes-out.json" ]
"$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent trajectories --trajectories "$tmp/holes.csv" --out "$tmp/holes-out.csv" --allow-invalid 2>"$tmp/err" >/dev/null
grep -q "no trajectory for scene $first" "$tmp/err"
grep -q "scene $second: pose 3" "$tmp/err"
[ "$(grep -c ',False,' "$tmp/holes-out.csv")" -eq 2 ]
diff <(grep -v -e "^$first," -e "^$second," "$tmp/holes-out.csv") <(grep -v -e "^$first," -e "^$second," "$tmp/constant_velocity-pdms-1.csv")
# A malformed file is one error naming the file and line, and nothing is written.
printf 'token,pose,x,y,heading\na,0,1,two,3\n' >"$tmp/bad.csv"
if "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent trajectories --trajectories "$tmp/bad.csv" --out "$tmp/bad-out.csv" 2>"$tmp/err"; then
  echo "a malformed trajectory file accepted"; exit 1
fi
grep -q "bad.csv: line 2: 'two' is not a number" "$tmp/err"
[ ! -e "$tmp/bad-out.csv" ]
if "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent trajectories --out "$tmp/x.csv" 2>"$tmp/err"; then
  echo "--agent trajectories without a file accepted"; exit 1
fi
grep -q -- "--trajectories FILE" "$tmp/err"
# The results never overwrite the trajectory file.
cp "$traj" "$tmp/mine.csv"
if "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split $split --agent trajectories --trajectories "$tmp/mine.csv" --out "$tmp/mine.csv" 2>"$tmp/err"; then
  echo "--out over --trajectories accepted"; exit 1
fi
grep -q "would overwrite --trajectories" "$tmp/err"
cmp "$traj" "$tmp/mine.csv"
# Nor the data set, under the CSV's name or the summary's, nor does viz draw over it.
cp "$tmp/mini.sqlite" "$tmp/data.csv"
cp "$tmp/mini.sqlite" "$tmp/data.json"
for data in "$tmp/data.csv" "$tmp/data.json"; do
  if "$sgdrive" evaluate --data "$data" --split $split --agent constant_velocity --out "$tmp/data.csv" 2>"$tmp/err"; then
    echo "--out over --data $data accepted"; exit 1
  fi
  grep -q "would overwrite --data" "$tmp/err"
  cmp "$tmp/mini.sqlite" "$data"
done
cp "$tmp/mini.sqlite" "$tmp/data.png"
token=$("$sgdrive" info --data "$tmp/mini.sqlite" --list $split | head -n 1)
if "$sgdrive" viz scene --data "$tmp/data.png" --token "$token" --out "$tmp/data.png" 2>"$tmp/err"; then
  echo "viz --out over --data accepted"; exit 1
fi
grep -q "would overwrite --data" "$tmp/err"
cmp "$tmp/mini.sqlite" "$tmp/data.png"
