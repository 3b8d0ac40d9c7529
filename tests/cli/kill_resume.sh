#!/usr/bin/env bash
# kill -9 at a random step, then --resume: `train ego-mlp` and a tiny stage 1b end byte for byte
# where an uninterrupted run does (weights, AdamW moments, run state), and the resumed run leaves
# no half-written checkpoint behind. The step is drawn at random ($RANDOM, printed) from those the
# log has reached, so a kill may fall inside a save.
set -eu
sgdrive=$1
tmp=$(mktemp -d); trap 'kill -9 $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
source "$(dirname "$0")/mini_world.bash"
export SGDRIVE_QUIET=1
make_mini_world "$sgdrive" 3 "$tmp/data.sqlite"

# rows LOG: the training rows LOG holds so far (0 before it exists).
rows() { local n; n=$(grep -c '"loss"' "$1" 2>/dev/null); echo "${n:-0}"; }
# run_killed LOG STEP COMMAND...: starts COMMAND (a program, so $! is its pid), kills it with
# SIGKILL once LOG has STEP rows.
run_killed() {
  local log=$1 step=$2; shift 2
  "$@" >/dev/null 2>&1 &
  local pid=$!
  while kill -0 $pid 2>/dev/null && [ "$(rows "$log")" -lt "$step" ]; do sleep 0.02; done
  kill -9 $pid 2>/dev/null || true
  wait $pid 2>/dev/null || true
}

# same_run A B: the final checkpoints of two runs hold the same bytes.
same_run() {
  local a b
  a=$1/$(cat "$1/latest") b=$2/$(cat "$2/latest")
  for f in model.safetensors optimizer.safetensors state.json; do
    cmp "$a/$f" "$b/$f" || { echo "FAIL: $f of $1 and $2 differ"; exit 1; }
  done
  if ls -a "$2" | grep -q '\.tmp-'; then echo "FAIL: $2 keeps a killed save: $(ls -a "$2")"; exit 1; fi
}

# The ego MLP: 1500 steps, a checkpoint every 60 ms (train.checkpoint_minutes), two kills.
echo '{"train": {"steps": 1500, "batch_size": 4, "checkpoint_minutes": 0.001, "log_interval": 1, "seed": 2}}' >"$tmp/mlp.json"
mlp=("$sgdrive" train ego-mlp --data "$tmp/data.sqlite" --config "$tmp/mlp.json" --threads 1)
"${mlp[@]}" --out "$tmp/mlp-whole" >/dev/null
step=$((RANDOM % 700 + 1))
echo "ego-mlp: kill at step $step"
run_killed "$tmp/mlp/log.jsonl" $step "${mlp[@]}" --out "$tmp/mlp"
step=$((step + RANDOM % 700 + 1))
echo "ego-mlp: resumed, killed again at step $step"
run_killed "$tmp/mlp/log.jsonl" $step "${mlp[@]}" --out "$tmp/mlp" --resume
"${mlp[@]}" --out "$tmp/mlp" --resume >/dev/null
same_run "$tmp/mlp-whole" "$tmp/mlp"

# Stage 1b of the tiny SGDrive: 8 steps, a checkpoint every step, killed once inside 1b.
write_short_run_config "$tmp/world.json"
python3 -c "
import json; c = json.load(open('$tmp/world.json'))
c['stage1b'].update({'steps': 8, 'checkpoint_interval': 1}); json.dump(c, open('$tmp/world.json', 'w'))"
world=("$sgdrive" train world --data "$tmp/data.sqlite" --config "$tmp/world.json" --max-samples 4 --threads 1)
"${world[@]}" --out "$tmp/world-whole" >/dev/null
step=$((RANDOM % 7 + 1))
echo "stage 1b: kill at step $step"
run_killed "$tmp/world/stage1b/log.jsonl" $step "${world[@]}" --out "$tmp/world"
[ "$(rows "$tmp/world/stage1b/log.jsonl")" -ge $step ] || { echo "FAIL: stage 1b ended before step $step"; exit 1; }
"${world[@]}" --out "$tmp/world" --resume >/dev/null
same_run "$tmp/world-whole/stage1b" "$tmp/world/stage1b"
echo "resumed runs are byte-identical"
