// Sizes of the InternVL3 network (docs/reference/internvl3.md §1–§3): vision tower, pixel shuffle, projector and
// Qwen2 language model. Torch-free, so the CLI can read and print it.
//
// Presets in configs/model/<name>.json: `internvl3-2b` (the checkpoint's sizes) and `tiny` (same
// architecture, trains on a 2-core CPU).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "common/config.h"

namespace sgdrive::vlm {

// InternViT (docs/reference/internvl3.md §2).
struct VisionConfig {
  int image_size = 448;  // tile side in pixels
  int patch_size = 14;
  int width = 1024;
  int layers = 24;
  int heads = 16;
  int mlp = 4096;
  double ln_eps = 1e-6;

  int grid() const { return image_size / patch_size; }  // patches per side
};

// mlp1 (docs/reference/internvl3.md §2.3): LayerNorm → Linear → GELU → Linear, into the LLM's width.
struct ProjectorConfig {
  double ln_eps = 1e-5;
};

// Qwen2 decoder (docs/reference/internvl3.md §3).
struct LlmConfig {
  int hidden = 1536;
  int layers = 28;
  int heads = 12;     // query heads
  int kv_heads = 2;   // GQA: query head h reads KV head h / (heads / kv_heads)
  int head_dim = 128;
  int intermediate = 8960;
  double rms_eps = 1e-6;
  double rope_theta = 1e6;
  int vocab_size = 151674;
  int max_positions = 32768;  // beyond it HF switches to dynamic-NTK RoPE (§1), which we do not implement
};

struct VlmConfig {
  std::string name;
  VisionConfig vision;
  double downsample_ratio = 0.5;  // pixel shuffle (§2.2): 2×2 patches → one token
  ProjectorConfig projector;
  LlmConfig llm;

  int shuffle_factor() const;                // 1 / downsample_ratio
  int shuffled_width() const;                // features per token after the pixel shuffle
  int tokens_per_tile() const;               // LLM tokens one image tile becomes
};

void read_config(ConfigReader& reader, VisionConfig& config);
void read_config(ConfigReader& reader, ProjectorConfig& config);
void read_config(ConfigReader& reader, LlmConfig& config);
// Also checks the sizes fit together (patches tile the image, heads divide widths, ...).
void read_config(ConfigReader& reader, VlmConfig& config);

// `name_or_path`: a built-in preset (internvl3-2b, tiny), a JSON file in sgdrive's layout, or a
// Hugging Face model directory (read_hf_vlm_config).
// The inverse of read_hf_vlm_config: InternVL's config.json (InternVLChatConfig with its
// vision_config and llm_config) for these sizes, as a hub directory holds it.
nlohmann::json hf_vlm_config_json(const VlmConfig& config);

VlmConfig load_vlm_config(const std::string& name_or_path);

// The sizes of an InternVL checkpoint as the hub ships it: DIR/config.json, InternVL's
// InternVLChatConfig with its `vision_config` (InternViT) and `llm_config` (Qwen2). Every size is
// read from the file; what this network does not implement is refused by name (another
// architecture, RMS-norm or QK-normalised ViTs, select_layer other than -1, pixel shuffle v1).
// Keys sgdrive does not need (transformers' bookkeeping, training switches) are ignored.
VlmConfig read_hf_vlm_config(const std::string& dir);
std::vector<std::string> builtin_vlm_configs();

// One parameter tensor of the checkpoint (docs/reference/internvl3.md §5): its name and shape.
struct TensorSpec {
  std::string name;
  std::vector<int64_t> shape;
  int64_t numel() const;
};

// Every parameter tensor the network has for `config`, with the original InternVL3 checkpoint
// names, in the order of §5's tables. Computed from the sizes alone (nothing is allocated).
std::vector<TensorSpec> checkpoint_tensors(const VlmConfig& config);
int64_t parameter_count(const VlmConfig& config);

}  // namespace sgdrive::vlm
