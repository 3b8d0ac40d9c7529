#!/usr/bin/env bash
# A Hugging Face model directory as input: the committed tiny-random InternVL3 checkpoint
# (tests/vlm/fixtures/tiny_internvl3, hub layout, no SGDrive tokens in its 2042-id vocabulary).
# `chat` streams an answer and its timings, reproducibly when sampling with a seed; `train world
# --model` starts stage 1 from the checkpoint, every tensor loaded, the vocabulary grown by the six
# SGDrive tokens, and the report saved; `export-model` writes the run back as a hub directory that
# these commands read; bad input gives one clear error.
set -u
sgdrive=$1
model=$(cd "$(dirname "$0")/../vlm/fixtures/tiny_internvl3" && pwd)
image=$(cd "$(dirname "$0")/../common/fixtures" && pwd)/rgb.png
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/expect_error.bash"
source "$(dirname "$0")/mini_world.bash"

# chat: 12 tiles and a thumbnail for one 37×29 image (4 tokens each); the answer, then the figures.
"$sgdrive" chat --model "$model" --image "$image" --max-new-tokens 8 "Describe the road ahead." \
  >"$tmp/answer" 2>"$tmp/figures" || fail "chat: $(cat "$tmp/figures")"
grep -q "^prompt: [0-9]* tokens (13 image tiles" "$tmp/figures" || fail "chat figures: $(cat "$tmp/figures")"
grep -q "^generation: 8 tokens in" "$tmp/figures" || fail "chat figures: $(cat "$tmp/figures")"
[ -s "$tmp/answer" ] || fail "chat printed no answer"
for run in 1 2; do
  "$sgdrive" chat --model "$model" --temperature 0.9 --top-p 0.8 --seed 5 --max-new-tokens 12 "Hello" \
    >"$tmp/sampled$run" 2>/dev/null || fail "chat --temperature"
done
cmp -s "$tmp/sampled1" "$tmp/sampled2" || fail "sampling with one seed gave two answers"
"$sgdrive" chat --model "$model" --temperature 0.9 --top-p 0.8 --seed 6 --max-new-tokens 12 "Hello" \
  >"$tmp/sampled3" 2>/dev/null
cmp -s "$tmp/sampled1" "$tmp/sampled3" && fail "seeds 5 and 6 sampled the same 12 tokens"
expect_error "--dtype 'half'" "$sgdrive" chat --model "$model" --dtype half "Hello"
mkdir "$tmp/no_tokenizer" && cp "$model/config.json" "$model/model.safetensors" "$tmp/no_tokenizer/"
expect_error "no tokenizer.json" "$sgdrive" chat --model "$tmp/no_tokenizer" "Hello"

# train world --model: a run config sized for the checkpoint (LLM width 64, 56-px tiles of 4 tokens,
# too few to select 16 agent queries from).
make_mini_world "$sgdrive" 11 "$tmp/mini.sqlite"
cat > "$tmp/world_model.json" <<'JSON'
{"base": "tiny", "hidden": 64, "encoder": {"heads": 2}, "agent": {"query_selection": false, "future_selection": false}}
JSON
cat > "$tmp/run.json" <<JSON
{"base": "tiny", "world_model": "$tmp/world_model.json", "features": {"num_frames": 1},
 "tiling": {"tile_size": 56, "max_tiles": 1}, "vision_pretraining": {"enabled": false}, "run_stage1a": false,
 "stage1b": {"steps": 2, "batch_size": 2, "warmup_steps": 1, "log_interval": 1}}
JSON
SGDRIVE_QUIET=1 "$sgdrive" train world --data "$tmp/mini.sqlite" --config "$tmp/run.json" --model "$model" \
  --out "$tmp/run" --max-samples 4 >"$tmp/train.log" 2>&1 || fail "train world --model: $(tail -5 "$tmp/train.log")"
report=$tmp/run/init_weights.json
[ -f "$report" ] || fail "no init_weights.json"
# 65 tensors: the tower's 4 + 2 layers × 14, the projector's 6, the LLM's embedding, 2 layers × 12,
# final norm and lm_head.
loaded=$(sed -n '/"loaded": \[/,/\]/p' "$report" | grep -c '"')
[ "$loaded" = 66 ] || fail "loaded $((loaded - 1)) tensors, want 65"  # the key's own line counts once
grep -q '"language_model.model.embed_tokens.weight: rows 2042 → 2048"' "$report" || fail "embedding not grown: $(cat "$report")"
grep -q '"language_model.lm_head.weight: rows 2042 → 2048"' "$report" || fail "lm_head not grown"
grep -q '"ignored": \[\]' "$report" || fail "ignored tensors: $(cat "$report")"
grep -q '"encoder\.' "$report" || fail "the world-query encoder is not listed as new"
grep -q "\"init_weights\": \"$model\"" "$tmp/run/config.json" || fail "the run config does not name the model"
ls "$tmp/run/stage1b"/* >/dev/null 2>&1 || fail "stage 1b wrote no checkpoint"
# The finished run loads back (its vocabulary grown again from the model's tokenizer): stage 2
# caches its query states and plans from them.
cat > "$tmp/planner.json" <<'JSON'
{"planner_preset": "tiny", "planner": {"cond_dim": 64}, "train": {"epochs": 1, "batch_size": 4, "warmup_steps": 1, "log_interval": 1}}
JSON
SGDRIVE_QUIET=1 "$sgdrive" train planner --world "$tmp/run" --data "$tmp/mini.sqlite" --config "$tmp/planner.json" \
  --out "$tmp/planner" >"$tmp/planner.log" 2>&1 || fail "train planner on the run: $(tail -3 "$tmp/planner.log")"
token=$("$sgdrive" info --data "$tmp/mini.sqlite" --list test | head -1)
"$sgdrive" plan --data "$tmp/mini.sqlite" --token "$token" --agent sgdrive --checkpoint "$tmp/planner" \
  >"$tmp/plan.json" 2>"$tmp/plan.log" || fail "plan with the run: $(cat "$tmp/plan.log")"
[ "$(grep -c '"heading"' "$tmp/plan.json")" = 8 ] || fail "plan: $(cat "$tmp/plan.json")"
# The run as a hub directory: chat and bench vlm read it, and a run started from it grows nothing.
"$sgdrive" export-model --run "$tmp/run" --out "$tmp/hub" >/dev/null || fail "export-model"
for f in config.json model.safetensors sgdrive_simworld.safetensors tokenizer.json tokenizer_config.json; do
  [ -f "$tmp/hub/$f" ] || fail "export-model wrote no $f"
done
"$sgdrive" chat --model "$tmp/hub" --max-new-tokens 4 "Hello" >/dev/null 2>&1 || fail "chat on the exported run"
"$sgdrive" bench vlm --model "$tmp/hub" --tokens 8 --out "$tmp/bench.json" >/dev/null 2>&1 ||
  fail "bench vlm on the exported run"
SGDRIVE_QUIET=1 "$sgdrive" train world --data "$tmp/mini.sqlite" --config "$tmp/run.json" --model "$tmp/hub" \
  --out "$tmp/run_from_hub" --max-samples 4 --stop-after 1 >/dev/null 2>&1 || fail "train world --model (exported)"
grep -q '"grown": \[\]' "$tmp/run_from_hub/init_weights.json" || fail "an exported run grew: $(cat "$tmp/run_from_hub/init_weights.json")"
expect_error "already exists" "$sgdrive" export-model --run "$tmp/run" --out "$tmp/hub"
# The same run again, --model another directory: refused by name.
expect_error "the run started from" "$sgdrive" train world --data "$tmp/mini.sqlite" --model "$tmp/no_tokenizer" \
  --out "$tmp/run" --resume
expect_error "not a directory" "$sgdrive" train world --data "$tmp/mini.sqlite" --config "$tmp/run.json" \
  --model "$tmp/absent" --out "$tmp/run2"
exit $status
