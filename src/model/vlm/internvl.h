// InternVL3 (docs/reference/internvl3.md §1–§4): vision tower → pixel shuffle → mlp1 → image rows
// in the Qwen2 sequence. Parameters carry the original checkpoint names (§5), so a safetensors file
// loads by named_parameters(). Compute dtype follows the parameters (float32 by default; `to(kBFloat16)`
// works), and the device is whatever the module was moved to.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <vector>

#include "model/vlm/qwen2.h"
#include "model/vlm/vit.h"
#include "model/vlm/vlm_config.h"

namespace sgdrive::vlm {

struct GenerationRequest {
  torch::Tensor input_ids;            // [L] int64 prompt, image slots included
  torch::Tensor pixel_values;         // optional [tiles, 3, S, S], in prompt order
  int64_t image_context_id = -1;      // <IMG_CONTEXT> (151667 for InternVL3, §1)
  int max_new_tokens = 32;
  std::vector<int64_t> stop_ids;      // e.g. <|im_end|> 151645, <|endoftext|> 151643
};

using TokenPredicate = std::function<bool(const std::vector<int64_t>& tokens)>;
// Picks the next token from its logits [vocab] float32 (a sampler; argmax when none is given).
using TokenChooser = std::function<int64_t(const torch::Tensor& logits)>;

struct DecodeOptions {
  int max_new_tokens = 32;
  std::vector<int64_t> stop_ids;
  TokenPredicate keep_going;  // asked after each token that is not a stop id: continue?
  TokenChooser choose;        // empty: greedy
  bool keep_logits = true;    // GenerationResult::logits (tokens × vocab floats: off for long chats)
};

struct GenerationResult {
  std::vector<int64_t> tokens;  // new tokens; ends with the stop id when one was produced
  torch::Tensor logits;         // [tokens, vocab] float32: the logits each token was chosen from
};

class InternVLImpl : public torch::nn::Module {
 public:
  explicit InternVLImpl(const VlmConfig& config);

  // pixel_values [N, 3, S, S] (normalised tiles, §6) → image embeddings [N, tokens_per_tile, hidden].
  torch::Tensor encode_images(const torch::Tensor& pixel_values);

  // Token embeddings of input_ids [B, L], with the rows whose id is image_context_id replaced, in
  // order, by the rows of image_embeddings [N, T, hidden] (§4.4). Their counts must match.
  torch::Tensor embed(const torch::Tensor& input_ids, const torch::Tensor& image_embeddings,
                      int64_t image_context_id);

  // The decoder over embeddings [B, L, hidden] → hidden states after the final RMSNorm (the state
  // SGDrive reads, docs/reference/sgdrive.md §3). mask: undefined = causal, else additive [B, 1|heads, L, past+L]
  // float (0 / -inf, docs/reference/sgdrive.md §5.2); positions: undefined = past .. past+L-1; cache: optional;
  // rows: undefined = every row's state, else only the rows [B, K] asked for (Qwen2ModelImpl).
  torch::Tensor prefill(const torch::Tensor& embeddings, const torch::Tensor& mask = {},
                        const torch::Tensor& positions = {}, KvCache* cache = nullptr, const torch::Tensor& rows = {});

  torch::Tensor logits(const torch::Tensor& hidden);  // lm_head

  // Greedy decoding with a KV cache (§4.5); no autograd.
  GenerationResult generate_greedy(const GenerationRequest& request);
  // The continuation of one sequence whose prefill filled `cache` and returned `hidden` [1, L, d]
  // (under any mask): each new token attends to everything before it. Stops at a stop id, after
  // max_new_tokens, or when `keep_going` (if given) says no to the tokens so far.
  GenerationResult decode(torch::Tensor hidden, KvCache& cache, const DecodeOptions& options);

  const VlmConfig& config() const { return config_; }

  InternVisionModel vision_model{nullptr};
  torch::nn::Sequential mlp1{nullptr};
  Qwen2ForCausalLm language_model{nullptr};

 private:
  VlmConfig config_;
};
TORCH_MODULE(InternVL);

// Rows of embeddings [B, L, H] whose id in input_ids [B, L] equals token_id replaced, in
// sequence order, by the rows of `rows` (any shape [..., H]); the counts must match.
torch::Tensor replace_token_rows(const torch::Tensor& embeddings, const torch::Tensor& input_ids, int64_t token_id,
                                 const torch::Tensor& rows);

// Random initialisation for training from scratch: matrices (and the CLS / position tables)
// N(0, 0.02), biases 0, norm weights 1, layer scales 0.1 (InternViT's initializer_factor, §1).
// Each tensor draws from its own stream derive_seed(seed, hash(name)), so the result depends on
// nothing but the seed.
void init_weights(torch::nn::Module& model, uint64_t seed);

}  // namespace sgdrive::vlm
