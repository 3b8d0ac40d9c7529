#include "model/vlm/vit.h"

#include "model/vlm/attention.h"

namespace sgdrive::vlm {

namespace F = torch::nn::functional;

InternVisionEmbeddingsImpl::InternVisionEmbeddingsImpl(const VisionConfig& c) : grid_(c.grid()) {
  class_embedding = register_parameter("class_embedding", torch::zeros({1, 1, c.width}));
  position_embedding = register_parameter("position_embedding", torch::zeros({1, 1 + c.grid() * c.grid(), c.width}));
  patch_embedding = register_module(
      "patch_embedding", torch::nn::Conv2d(torch::nn::Conv2dOptions(3, c.width, c.patch_size).stride(c.patch_size)));
}

// The learned grid, bicubic-resampled to a different patch grid in float32 (align_corners false,
// PyTorch's a = −0.75, §2.1); the identity for the native tile size.
torch::Tensor InternVisionEmbeddingsImpl::positions_for(int64_t rows, int64_t columns) {
  if (rows == grid_ && columns == grid_) return position_embedding;
  const int64_t width = position_embedding.size(2);
  torch::Tensor table = position_embedding.narrow(1, 1, grid_ * grid_).to(torch::kFloat);
  table = table.reshape({1, grid_, grid_, width}).permute({0, 3, 1, 2});
  table = F::interpolate(table, F::InterpolateFuncOptions()
                                    .size(std::vector<int64_t>{rows, columns})
                                    .mode(torch::kBicubic)
                                    .align_corners(false));
  table = table.reshape({1, width, rows * columns}).permute({0, 2, 1}).to(position_embedding.scalar_type());
  return torch::cat({position_embedding.narrow(1, 0, 1), table}, 1);
}

torch::Tensor InternVisionEmbeddingsImpl::forward(const torch::Tensor& pixel_values) {
  torch::Tensor patches = patch_embedding(pixel_values.to(class_embedding.scalar_type()));  // [B, W, rows, cols]
  const int64_t batch = patches.size(0), rows = patches.size(2), columns = patches.size(3);
  patches = patches.flatten(2).transpose(1, 2);                                            // [B, rows·cols, W]
  torch::Tensor h = torch::cat({class_embedding.expand({batch, 1, -1}), patches}, 1);
  return h + positions_for(rows, columns);
}

InternAttentionImpl::InternAttentionImpl(const VisionConfig& c) : heads_(c.heads) {
  qkv = register_module("qkv", torch::nn::Linear(c.width, 3 * c.width));
  proj = register_module("proj", torch::nn::Linear(c.width, c.width));
}

torch::Tensor InternAttentionImpl::forward(const torch::Tensor& x) {
  const int64_t B = x.size(0), L = x.size(1), W = x.size(2), D = W / heads_;
  // [B, L, 3W] → [3, B, heads, L, D]: Q rows first, then K, then V; head h = rows h·D .. h·D+D-1 (§5.2).
  torch::Tensor qkv_heads = qkv(x).view({B, L, 3, heads_, D}).permute({2, 0, 3, 1, 4});
  torch::Tensor o = attention(qkv_heads[0], qkv_heads[1], qkv_heads[2], torch::Tensor());
  return proj(o.transpose(1, 2).reshape({B, L, W}));
}

InternMlpImpl::InternMlpImpl(const VisionConfig& c) {
  fc1 = register_module("fc1", torch::nn::Linear(c.width, c.mlp));
  fc2 = register_module("fc2", torch::nn::Linear(c.mlp, c.width));
}

torch::Tensor InternMlpImpl::forward(const torch::Tensor& x) { return fc2(F::gelu(fc1(x))); }  // exact (erf) GELU

InternVisionEncoderLayerImpl::InternVisionEncoderLayerImpl(const VisionConfig& c) {
  ls1 = register_parameter("ls1", torch::ones({c.width}));
  ls2 = register_parameter("ls2", torch::ones({c.width}));
  attn = register_module("attn", InternAttention(c));
  mlp = register_module("mlp", InternMlp(c));
  auto norm = torch::nn::LayerNormOptions({c.width}).eps(c.ln_eps);
  norm1 = register_module("norm1", torch::nn::LayerNorm(norm));
  norm2 = register_module("norm2", torch::nn::LayerNorm(norm));
}

torch::Tensor InternVisionEncoderLayerImpl::forward(const torch::Tensor& x) {
  torch::Tensor h = x + ls1 * attn(norm1(x));
  return h + ls2 * mlp(norm2(h));
}

InternVisionEncoderImpl::InternVisionEncoderImpl(const VisionConfig& c) {
  layers = register_module("layers", torch::nn::ModuleList());
  for (int i = 0; i < c.layers; ++i) layers->push_back(InternVisionEncoderLayer(c));
}

torch::Tensor InternVisionEncoderImpl::forward(torch::Tensor x) {
  for (const auto& layer : *layers) x = layer->as<InternVisionEncoderLayer>()->forward(x);
  return x;
}

InternVisionModelImpl::InternVisionModelImpl(const VisionConfig& c) {
  embeddings = register_module("embeddings", InternVisionEmbeddings(c));
  encoder = register_module("encoder", InternVisionEncoder(c));
}

torch::Tensor InternVisionModelImpl::forward(const torch::Tensor& pixel_values) {
  return encoder(embeddings(pixel_values));
}

}  // namespace sgdrive::vlm
