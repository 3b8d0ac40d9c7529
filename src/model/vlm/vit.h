// InternViT (docs/reference/internvl3.md §2.1): patch embedding + CLS + learned positions, then pre-norm
// encoder layers with layer scale. Module and parameter names are the checkpoint's (§5.2).
#pragma once

#include <torch/torch.h>

#include "model/vlm/vlm_config.h"

namespace sgdrive::vlm {

class InternVisionEmbeddingsImpl : public torch::nn::Module {
 public:
  explicit InternVisionEmbeddingsImpl(const VisionConfig& config);
  // pixel_values [B, 3, H, W] → [B, 1 + patches, width], CLS first, patch index = row · columns + column.
  torch::Tensor forward(const torch::Tensor& pixel_values);

  torch::Tensor class_embedding;     // [1, 1, width]
  torch::Tensor position_embedding;  // [1, 1 + grid², width]
  torch::nn::Conv2d patch_embedding{nullptr};

 private:
  torch::Tensor positions_for(int64_t rows, int64_t columns);
  int grid_;
};
TORCH_MODULE(InternVisionEmbeddings);

class InternAttentionImpl : public torch::nn::Module {
 public:
  explicit InternAttentionImpl(const VisionConfig& config);
  torch::Tensor forward(const torch::Tensor& x);  // full (non-causal) self-attention

  torch::nn::Linear qkv{nullptr}, proj{nullptr};  // qkv fused: rows [Q | K | V] (§5.2)

 private:
  int heads_;
};
TORCH_MODULE(InternAttention);

class InternMlpImpl : public torch::nn::Module {
 public:
  explicit InternMlpImpl(const VisionConfig& config);
  torch::Tensor forward(const torch::Tensor& x);

  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
};
TORCH_MODULE(InternMlp);

class InternVisionEncoderLayerImpl : public torch::nn::Module {
 public:
  explicit InternVisionEncoderLayerImpl(const VisionConfig& config);
  torch::Tensor forward(const torch::Tensor& x);

  torch::Tensor ls1, ls2;  // layer scale, [width]
  InternAttention attn{nullptr};
  InternMlp mlp{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr};
};
TORCH_MODULE(InternVisionEncoderLayer);

class InternVisionEncoderImpl : public torch::nn::Module {
 public:
  explicit InternVisionEncoderImpl(const VisionConfig& config);
  torch::Tensor forward(torch::Tensor x);

  torch::nn::ModuleList layers{nullptr};
};
TORCH_MODULE(InternVisionEncoder);

class InternVisionModelImpl : public torch::nn::Module {
 public:
  explicit InternVisionModelImpl(const VisionConfig& config);
  // pixel_values [B, 3, S, S] → last encoder layer's output [B, 1 + patches, width] (no post-norm, §1).
  torch::Tensor forward(const torch::Tensor& pixel_values);

  InternVisionEmbeddings embeddings{nullptr};
  InternVisionEncoder encoder{nullptr};
};
TORCH_MODULE(InternVisionModel);

}  // namespace sgdrive::vlm
