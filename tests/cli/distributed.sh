#!/usr/bin/env bash
# Distributed training on c10d (TCPStore rendezvous, Gloo over loopback), two ranks started by
# `sgdrive launch`:
# - ego-mlp, stage 1 (vision pretraining, 1a, 1b), the stage-2 planner and stage 3 on 2 ranks equal the 1-rank run of the same global batch: every
#   logged loss to 1e-5 and the weights of the last checkpoint as compare_runs.py says (float32
#   sums taken in another order — each rank's mean over half the batch, then the mean of the two —
#   through a few AdamW steps); both ranks hold the same weights at the start and at the end (the
#   trainer checks);
# - only rank 0 writes: one log row per step;
# - the stage-2 query caches computed by 2 ranks are the 1-rank files byte for byte;
# - evaluation on 2 ranks writes the 1-rank CSVs byte for byte (ego-mlp, sgdrive, human);
# - stage-1 and stage-2 runs stopped on 2 ranks resume on 1 rank to the 1-rank run's result, and a
#   stage-2 run stopped and resumed on 2 ranks is the uninterrupted one bit for bit;
# - with --shard-optimizer (ZeRO stage 1) ego-mlp and stage 2 on 2 ranks are the unsharded 2-rank
#   runs bit for bit, checkpoints included, and resume unsharded on 1 rank;
# - a rank killed mid-run fails the job within the collective timeout, naming the rank;
# - a batch that does not split over the ranks is a clear error.
set -eu
sgdrive=$1
here=$(dirname "$0")
export SGDRIVE_DIST_TIMEOUT=120  # a rank that cannot join fails the test in minutes, not the default half hour
tmp=$(mktemp -d); trap '[ -n "${KEEP:-}" ] || rm -rf "$tmp"' EXIT
source "$here/mini_world.bash"
source "$here/expect_error.bash"
make_mini_world "$sgdrive" 5 "$tmp/mini.sqlite"
port=$((20000 + RANDOM % 20000))
launch() { port=$((port + 1)); "$sgdrive" launch --nproc 2 --master-port "$port" -- "$@"; }
# Losses to 1e-5; weights: see compare_runs.py (lr 1e-3 × 6 steps bounds an element's whole movement).
compare() { /usr/bin/python3 "$here/compare_runs.py" "$1" "$2" 1e-5 1e-3; }

# ego-mlp: 6 steps of a global batch of 8.
cat > "$tmp/ego.json" <<'JSON'
{"train": {"steps": 6, "batch_size": 8, "lr": 0.001, "warmup_steps": 1, "log_interval": 1, "eval_interval": 0}}
JSON
ego=(train ego-mlp --data "$tmp/mini.sqlite" --config "$tmp/ego.json" --threads 1)
SGDRIVE_QUIET=1 "$sgdrive" "${ego[@]}" --out "$tmp/ego1" >/dev/null
SGDRIVE_QUIET=1 launch "${ego[@]}" --out "$tmp/ego2" >/dev/null 2>"$tmp/ego2.log" || { cat "$tmp/ego2.log"; exit 1; }
grep -q "rank 1 of 2 joined the job" "$tmp/ego2.log"
[ "$(wc -l <"$tmp/ego2/log.jsonl")" -eq 6 ] || { echo "rank 0 alone should log, once per step"; cat "$tmp/ego2/log.jsonl"; exit 1; }
compare "$tmp/ego1" "$tmp/ego2"
SGDRIVE_QUIET=1 launch "${ego[@]}" --out "$tmp/ego2z" --shard-optimizer >/dev/null 2>&1
for f in model.safetensors optimizer.safetensors; do cmp "$tmp/ego2/step-00000006/$f" "$tmp/ego2z/step-00000006/$f"; done
# Saves by time are collective too: the ranks agree on the time since the last (its mean), so a
# save every step by the clock neither hangs a rank nor changes a step.
sed 's/"eval_interval": 0/"eval_interval": 0, "checkpoint_minutes": 1e-6/' "$tmp/ego.json" >"$tmp/ego_timed.json"
SGDRIVE_QUIET=1 SGDRIVE_DIST_TIMEOUT=60 launch train ego-mlp --data "$tmp/mini.sqlite" --config "$tmp/ego_timed.json" \
  --threads 1 --out "$tmp/ego2t" --shard-optimizer >/dev/null 2>"$tmp/ego2t.log" || { cat "$tmp/ego2t.log"; exit 1; }
for f in model.safetensors optimizer.safetensors; do cmp "$tmp/ego2z/step-00000006/$f" "$tmp/ego2t/step-00000006/$f"; done

# Any launcher that sets torchrun's variables works, e.g. two ranks started by hand. (Debian's
# torchrun, torch 1.13 on Python 3.11, fails before starting a rank: its elastic agent's Std flags.)
port=$((port + 1))
for rank in 0 1; do
  RANK=$rank WORLD_SIZE=2 LOCAL_RANK=$rank LOCAL_WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=$port SGDRIVE_QUIET=1 \
    "$sgdrive" "${ego[@]}" --out "$tmp/ego_by_hand" >/dev/null 2>"$tmp/by_hand_$rank.log" &
done
wait %1 && wait %2 || { cat "$tmp"/by_hand_*.log; exit 1; }
compare "$tmp/ego1" "$tmp/ego_by_hand"

# Stage 2 on a short stage-1 run: the planner's diffusion loss draws t and ε for the whole batch.
write_short_run_config "$tmp/run.json"
world=(train world --data "$tmp/mini.sqlite" --config "$tmp/run.json" --threads 1)
SGDRIVE_QUIET=1 "$sgdrive" "${world[@]}" --out "$tmp/world" >/dev/null
# Stage 1 on 2 ranks (vision pretraining, 1a, 1b): the losses normalise over the whole batch and
# draw the BCE voxels over the whole batch's, so every stage equals the 1-rank one.
SGDRIVE_QUIET=1 launch "${world[@]}" --out "$tmp/world2" >/dev/null 2>"$tmp/world2.log" || { cat "$tmp/world2.log"; exit 1; }
# Weights: the tower trains 2 steps at lr 2e-3 (vision), the rest 1 + 2 steps at 1e-3 after it,
# with gradients clipped from norms of 200-400 to 1, so a few more elements sit near AdamW's eps.
for stage in vision stage1a stage1b; do
  /usr/bin/python3 "$here/compare_runs.py" "$tmp/world/$stage" "$tmp/world2/$stage" 1e-5 4e-3 1e-3
done
cmp "$tmp/world/detection_thresholds.json" "$tmp/world2/detection_thresholds.json"
# Stopped after the vision pretraining's first step on 2 ranks, resumed on 1: the 1-rank run.
SGDRIVE_QUIET=1 launch "${world[@]}" --out "$tmp/world21" --stop-after 1 >/dev/null 2>"$tmp/world21.log" ||
  { cat "$tmp/world21.log"; exit 1; }
[ "$(cat "$tmp/world21/vision/latest")" = "step-00000001" ] && [ ! -e "$tmp/world21/stage1a" ]
SGDRIVE_QUIET=1 "$sgdrive" "${world[@]}" --out "$tmp/world21" --resume >/dev/null
for stage in vision stage1a stage1b; do
  /usr/bin/python3 "$here/compare_runs.py" "$tmp/world/$stage" "$tmp/world21/$stage" 1e-5 4e-3 1e-3
done
cat > "$tmp/stage2.json" <<'JSON'
{"planner_preset": "tiny", "planner": {"init_mode": "learned_prior"},
 "train": {"steps": 4, "batch_size": 4, "lr": 0.001, "warmup_steps": 1, "log_interval": 1}}
JSON
planner=(train planner --world "$tmp/world" --data "$tmp/mini.sqlite" --config "$tmp/stage2.json" --threads 2)
SGDRIVE_QUIET=1 "$sgdrive" "${planner[@]}" --out "$tmp/plan1" >/dev/null
SGDRIVE_QUIET=1 launch "${planner[@]}" --out "$tmp/plan2" >/dev/null 2>"$tmp/plan2.log" || { cat "$tmp/plan2.log"; exit 1; }
compare "$tmp/plan1" "$tmp/plan2"
# Each rank cached a share of the scenes; rank 0 merged them into the very files one process writes.
grep -q "rank 1 of 2 caches scenes 4..6 of the 6 to cache" "$tmp/plan2.log" || { cat "$tmp/plan2.log"; exit 1; }
for split in train test; do
  diff <(ls "$tmp/plan1/cache-$split") <(ls "$tmp/plan2/cache-$split")
  for f in "$tmp/plan1/cache-$split"/*; do cmp "$f" "$tmp/plan2/cache-$split/$(basename "$f")"; done
done
# Stopped after 2 steps on 2 ranks, resumed on 1.
SGDRIVE_QUIET=1 launch "${planner[@]}" --out "$tmp/plan21" --stop-after 2 >/dev/null 2>"$tmp/plan21.log" ||
  { cat "$tmp/plan21.log"; exit 1; }
[ "$(cat "$tmp/plan21/latest")" = "step-00000002" ]
SGDRIVE_QUIET=1 "$sgdrive" "${planner[@]}" --out "$tmp/plan21" --resume >/dev/null
compare "$tmp/plan1" "$tmp/plan21"
# Stopped and resumed on 2 ranks: the uninterrupted 2-rank run, bit for bit.
SGDRIVE_QUIET=1 launch "${planner[@]}" --out "$tmp/plan22" --stop-after 2 >/dev/null 2>&1
SGDRIVE_QUIET=1 launch "${planner[@]}" --out "$tmp/plan22" --resume >/dev/null 2>&1
cmp "$tmp/plan2/$(cat "$tmp/plan2/latest")/model.safetensors" "$tmp/plan22/$(cat "$tmp/plan22/latest")/model.safetensors"

# With the optimiser state sharded (ZeRO stage 1): the unsharded 2-rank run bit for bit, its
# checkpoint (AdamW's moments gathered whole) byte for byte; stopped sharded on 2 ranks, it resumes
# unsharded on 1 rank to the unsharded 2 → 1 resume's bits.
SGDRIVE_QUIET=1 launch "${planner[@]}" --out "$tmp/plan2z" --shard-optimizer >/dev/null 2>"$tmp/plan2z.log" ||
  { cat "$tmp/plan2z.log"; exit 1; }
for f in model.safetensors optimizer.safetensors state.json; do
  cmp "$tmp/plan2/$(cat "$tmp/plan2/latest")/$f" "$tmp/plan2z/$(cat "$tmp/plan2z/latest")/$f"
done
grep -q '"broadcast_bytes"' "$tmp/plan2z/log.jsonl" || { echo "no broadcast traffic logged"; exit 1; }
SGDRIVE_QUIET=1 launch "${planner[@]}" --out "$tmp/plan2z1" --shard-optimizer --stop-after 2 >/dev/null 2>&1
SGDRIVE_QUIET=1 "$sgdrive" "${planner[@]}" --out "$tmp/plan2z1" --resume >/dev/null
cmp "$tmp/plan21/$(cat "$tmp/plan21/latest")/model.safetensors" "$tmp/plan2z1/$(cat "$tmp/plan2z1/latest")/model.safetensors"

# Stage 3 (DiffGRPO) from that planner: each rank rolls out and scores its own scenes; the chains
# draw their noise as the whole batch's would.
rft=(train rft --planner "$tmp/plan1" --data "$tmp/mini.sqlite" --threads 1)
SGDRIVE_QUIET=1 "$sgdrive" "${rft[@]}" --out "$tmp/rft1" >/dev/null
SGDRIVE_QUIET=1 launch "${rft[@]}" --out "$tmp/rft2" >/dev/null 2>"$tmp/rft2.log" || { cat "$tmp/rft2.log"; exit 1; }
compare "$tmp/rft1" "$tmp/rft2"

# Evaluation: the ranks share out the planning, rank 0 scores; the CSV is the 1-rank one, byte for byte.
for agent in "ego_mlp --checkpoint $tmp/ego1" "sgdrive --checkpoint $tmp/plan1"; do
  name=${agent%% *}
  evaluate=(evaluate --data "$tmp/mini.sqlite" --split train --agent $agent --metric pdms,epdms --threads 1)
  SGDRIVE_QUIET=1 "$sgdrive" "${evaluate[@]}" --out "$tmp/$name-1.csv" >/dev/null
  SGDRIVE_QUIET=1 launch "${evaluate[@]}" --out "$tmp/$name-2.csv" >/dev/null 2>"$tmp/eval2.log" ||
    { cat "$tmp/eval2.log"; exit 1; }
  grep -q "rank 1 of 2 plans scenes 4..6 of 6" "$tmp/eval2.log" || { cat "$tmp/eval2.log"; exit 1; }
  for metric in pdms epdms; do cmp "$tmp/$name-1-$metric.csv" "$tmp/$name-2-$metric.csv"; done
  [ "$(wc -l <"$tmp/$name-1-pdms.csv")" -eq 7 ]  # the 6 train scenes, shared out 3 + 3
done
# The human (privileged: it plans with the metric cache) is scored by rank 0 alone.
SGDRIVE_QUIET=1 "$sgdrive" evaluate --data "$tmp/mini.sqlite" --split train --agent human --out "$tmp/human-1.csv" >/dev/null
SGDRIVE_QUIET=1 launch evaluate --data "$tmp/mini.sqlite" --split train --agent human --out "$tmp/human-2.csv" >/dev/null 2>&1
cmp "$tmp/human-1.csv" "$tmp/human-2.csv"

# A batch of 3 does not split over 2 ranks (expect_error records a failure in $status).
set +e
sed 's/"batch_size": 8/"batch_size": 3/' "$tmp/ego.json" > "$tmp/ego3.json"
port=$((port + 1))
expect_error "does not split evenly over 2 ranks" "$sgdrive" launch --nproc 2 --master-port "$port" -- \
  train ego-mlp --data "$tmp/mini.sqlite" --config "$tmp/ego3.json" --threads 1 --out "$tmp/ego3"

# A command that is not a rank's (here: generate) refuses to run in a job rather than write twice.
port=$((port + 1))
expect_error "does not run as a rank of a distributed job" "$sgdrive" launch --nproc 2 --master-port "$port" -- \
  generate --preset "$tmp/mini.sqlite.json" --out "$tmp/twice.sqlite"
[ ! -e "$tmp/twice.sqlite" ] || fail "generate wrote under launch"
set -e

# Rank 1 killed mid-run: the job fails within the timeout and names it.
sed 's/"steps": 6/"steps": 1000000/' "$tmp/ego.json" > "$tmp/ego_long.json"
port=$((port + 1))
start=$(date +%s)
SGDRIVE_DIST_TIMEOUT=60 "$sgdrive" launch --nproc 2 --master-port "$port" -- train ego-mlp --data "$tmp/mini.sqlite" \
  --config "$tmp/ego_long.json" --threads 1 --out "$tmp/ego_long" >/dev/null 2>"$tmp/long.log" &
job=$!
for _ in $(seq 1 600); do [ -s "$tmp/ego_long/log.jsonl" ] && break; sleep 0.1; done
[ -s "$tmp/ego_long/log.jsonl" ] || { echo "the long run never logged"; cat "$tmp/long.log"; exit 1; }
pid=$(sed -n 's/^launch: rank 1 is pid \([0-9]*\)$/\1/p' "$tmp/long.log")
kill -9 "$pid"
job_status=0; wait "$job" || job_status=$?
[ "$job_status" -ne 0 ] || { echo "the job succeeded with a rank killed"; exit 1; }
[ $(($(date +%s) - start)) -lt 120 ] || { echo "the job took too long to fail"; exit 1; }
grep -q "rank 1 (pid $pid) was killed by signal 9" "$tmp/long.log" || { cat "$tmp/long.log"; exit 1; }
exit $status
