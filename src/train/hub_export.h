// A stage-1 run as a Hugging Face model directory, so that InternVL's own tools (and sgdrive chat,
// bench vlm --model, train world --model) read its VLM:
//   config.json             InternVLChatConfig of the run's VLM (vocabulary with SGDrive's tokens),
//                           plus "sgdrive_run_config": the run's own config;
//   model.safetensors       the VLM under InternVL's tensor names (shards past 5 GB);
//   sgdrive_simworld.safetensors the world-query banks, encoder and heads, under the run's names;
//   tokenizer.json, tokenizer_config.json, special_tokens_map.json, generation_config.json;
//   detection_thresholds.json when the run has one.
// Written into OUT.partial and renamed, so OUT is complete or absent.
#pragma once

#include <string>

namespace sgdrive {

// `dtype`: "float32" (bit-exact) or "bfloat16" (as hubs ship InternVL3).
void export_world_run(const std::string& run_dir, const std::string& out, const std::string& dtype);

}  // namespace sgdrive
