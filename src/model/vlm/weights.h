// Module weights ↔ checkpoint tensors, by name (docs/reference/internvl3.md §5). A module's parameter path
// is its checkpoint name (`vision_model.encoder.layers.3.attn.qkv.weight`), so loading maps every
// checkpoint tensor onto module.named_parameters() / named_buffers() and reports, by name, what is
// missing, unexpected or mis-shaped.
//
//   LoadReport r = load_weights(model, Checkpoint::open("InternVL3-2B/"));   // strict by default
//   save_weights(model, "out/", torch::kBFloat16);
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "model/vlm/safetensors.h"

namespace sgdrive::vlm {

struct LoadOptions {
  bool strict = true;  // any missing / unexpected / mis-shaped tensor fails, the module untouched
  // Checkpoint tensors the module lacks are skipped (listed in `unexpected`) rather than an error.
  bool ignore_unexpected = false;
  // The module's vocabulary may extend the checkpoint's: the embedding and lm_head rows the
  // checkpoint has are copied, the rows past them are new tokens (docs/reference/sgdrive.md §3): their input
  // embedding keeps the module's initialisation and their lm_head rows become the mean of the
  // loaded rows, as InternVL's fine-tuning does after resize_token_embeddings.
  bool grow_vocabulary = false;
};

struct LoadReport {
  std::vector<std::string> loaded;      // checkpoint names copied into the module
  std::vector<std::string> missing;     // module parameters the checkpoint lacks
  std::vector<std::string> unexpected;  // checkpoint tensors the module lacks
  std::vector<std::string> mis_shaped;  // "name: checkpoint [a, b], module [c, d]"
  std::vector<std::string> grown;       // "name: rows a → b" (grow_vocabulary)
  bool lm_head_from_embedding = false;  // §5.4 fallback applied

  bool complete() const { return missing.empty() && unexpected.empty() && mis_shaped.empty(); }
  // As complete(), but tensors the checkpoint has and the module does not are allowed.
  bool sufficient() const { return missing.empty() && mis_shaped.empty(); }
  // The problems on one line, kind by kind, at most 20 names in all, then a count of the rest.
  std::string describe() const;
};

// Checkpoint names grouped by the original (§5) name they load into. Original checkpoints map
// each name to itself; a converted `-hf` checkpoint (§5.5, names unverified: recognised by
// vision_tower. / multi_modal_projector. / model. / lm_head.weight) is renamed back, its split
// attention.{q,k,v}_proj listed in q, k, v order for one fused attn.qkv.
using HfNameMap = std::map<std::string, std::vector<std::string>>;
HfNameMap original_names(const std::vector<std::string>& checkpoint_names);

// "float32" or "bfloat16" (a --dtype option's values) → the dtype; anything else is an Error.
torch::ScalarType parse_dtype(const std::string& name);

// Copies every matching tensor into the module, converting to each parameter's dtype and device.
// Buffers the checkpoint lacks keep their values (they are derived, e.g. RoPE tables; §5.1 says
// none are stored). If `language_model.lm_head.weight` is absent but the embedding is present, the
// head is copied from the embedding with a warning (§5.4). Reads `-hf` checkpoints too.
LoadReport load_weights(torch::nn::Module& module, const Checkpoint& checkpoint, const LoadOptions& options = {});

// The module's parameters under their checkpoint names, converted to `dtype`.
TensorMap module_tensors(const torch::nn::Module& module, torch::ScalarType dtype);

// Saves the parameters (not the derived buffers) through write_checkpoint; returns the path to
// open. 5 GB shards like the HF writer's default `max_shard_size="5GB"`.
std::string save_weights(const torch::nn::Module& module, const std::string& folder,
                         torch::ScalarType dtype = torch::kBFloat16, uint64_t max_shard_bytes = 5'000'000'000ull);

}  // namespace sgdrive::vlm
