#!/usr/bin/env bash
# sgdrive bench train: one tiny stage-1b step with random weights. The JSON report's token count,
# parameter counts and parameter-state memory against values computed here from the tiny presets;
# --llm-layers drops exactly one decoder layer's parameters; bad options are clear errors.
set -u
sgdrive=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/expect_error.bash"
field() { sed -n "s/^  \"$2\": \([^,]*\),\{0,1\}$/\1/p" "$1"; }

"$sgdrive" bench train --config tiny --steps 2 --out "$tmp/full.json" > "$tmp/full.txt" || fail "bench train tiny"
"$sgdrive" bench train --config tiny --steps 1 --llm-layers 1 --out "$tmp/one.json" > /dev/null || fail "--llm-layers 1"
grep -q "^step 2: forward" "$tmp/full.txt" || fail "no line for step 2: $(cat "$tmp/full.txt")"
# Tokens: 460 text + 4 frames × 64 image tokens (one 224 tile, 16² patches pixel-shuffled by ½) +
# 131 queries (49 + 16 + 1 current, 49 + 16 future) + 80 answer tokens.
[ "$(field "$tmp/full.json" tokens)" = 927 ] || fail "tokens $(field "$tmp/full.json" tokens), want 927"
[ "$(field "$tmp/full.json" batch_size)" = 4 ] || fail "batch size: the tiny config's stage1b.batch_size is 4"
params=$(field "$tmp/full.json" parameters)
trainable=$(field "$tmp/full.json" trainable_parameters)
# tiny's stage 1b freezes the vision tower and the projector. The tower (width 128, 14-px patches,
# 16² of them, 2 layers, MLP 512): class token, position table, patch convolution, and per layer
# qkv, proj, fc1, fc2, two layer scales and two LayerNorms; the projector: LayerNorm(512),
# Linear(512, 256), Linear(256, 256).
vit=$((128 + 257 * 128 + 3 * 14 * 14 * 128 + 128 +
       2 * (128 * 384 + 384 + 128 * 128 + 128 + 128 * 512 + 512 + 512 * 128 + 128 + 2 * 128 + 2 * 2 * 128)))
projector=$((2 * 512 + 512 * 256 + 256 + 256 * 256 + 256))
[ "$trainable" = $((params - vit - projector)) ] || fail "trainable $trainable of $params, want all but the tower's $vit and the projector's $projector"
# One Qwen2 decoder layer of the tiny LLM (d 256, 4 heads, 2 KV heads of 64, MLP 768): q 256·256 + 256,
# k and v 256·128 + 128 each, o 256·256, gate/up/down 3·256·768, two RMSNorms 2·256.
layer=$((256 * 256 + 256 + 2 * (256 * 128 + 128) + 256 * 256 + 3 * 256 * 768 + 2 * 256))
[ $((params - $(field "$tmp/one.json" parameters))) = "$layer" ] || fail "one layer fewer: $params - $(field "$tmp/one.json" parameters), want $layer"
# fp32 weights (4 bytes each) + gradients and AdamW's two moments (12 bytes per trainable parameter).
awk -v gb="$(field "$tmp/full.json" parameter_state_gb)" -v p="$params" -v t="$trainable" \
  'BEGIN { exit !(gb > 0 && (gb - 4e-9 * p - 12e-9 * t) ^ 2 < 1e-18) }' || fail "parameter state $(field "$tmp/full.json" parameter_state_gb) GB for $params parameters, $trainable trainable"
awk -v s="$(field "$tmp/full.json" step_s)" -v f="$(field "$tmp/full.json" forward_s)" -v b="$(field "$tmp/full.json" backward_s)" \
  'BEGIN { exit !(s > 0 && f > 0 && b > 0 && f + b <= s) }' || fail "step times $(cat "$tmp/full.json")"

expect_error "--llm-layers 3: 'tiny' has 2 decoder layers" "$sgdrive" bench train --config tiny --llm-layers 3 --out "$tmp/none.json"
expect_error "--steps must be at least 1" "$sgdrive" bench train --config tiny --steps 0
expect_error "missing.json" "$sgdrive" bench train --config "$tmp/missing.json"
[ ! -e "$tmp/none.json" ] || fail "a failed bench wrote its report"
exit $status
