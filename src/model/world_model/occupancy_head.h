// The occupancy head of SGDrive's scene queries (docs/reference/sgdrive.md §6.1): a VAE-style 2-D decoder
// (`Decoder2D`, after OccWorld) from the token_grid² scene-token states to a binary voxel grid, and
// its loss (class-weighted CE + resampled BCE). One instance for t, another for t+n.
#pragma once

#include <torch/torch.h>

#include "model/world_model/loss_share.h"
#include "model/world_model/world_model_config.h"

namespace sgdrive::world_model {

// GroupNorm of §6.1: 32 groups, or C/4 when C ≤ 32.
torch::nn::GroupNorm decoder_group_norm(int64_t channels);

// GN → swish → conv3×3 → GN → swish → conv3×3, plus the input (through a 1×1 conv when the width
// changes). Dropout is 0 in the released code, so there is none.
class ResBlockImpl : public torch::nn::Module {
 public:
  ResBlockImpl(int64_t in, int64_t out);
  torch::Tensor forward(const torch::Tensor& x);

  torch::nn::GroupNorm norm1{nullptr}, norm2{nullptr};
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr}, shortcut{nullptr};
};
TORCH_MODULE(ResBlock);

// GN, 1×1 q/k/v, one softmax head over all H·W positions scaled by 1/√C, 1×1 projection, residual.
class SpatialAttentionImpl : public torch::nn::Module {
 public:
  explicit SpatialAttentionImpl(int64_t channels);
  torch::Tensor forward(const torch::Tensor& x);

  torch::nn::GroupNorm norm{nullptr};
  torch::nn::Conv2d q{nullptr}, k{nullptr}, v{nullptr}, proj{nullptr};
};
TORCH_MODULE(SpatialAttention);

class OccupancyDecoderImpl : public torch::nn::Module {
 public:
  // `hidden`: d, the width of the token states.
  OccupancyDecoderImpl(int64_t hidden, const OccupancyDecoderConfig& config, double linear_init_std = kReleasedLinearStd);
  // tokens [B, token_grid², d] (row-major: token k → row k / grid = x, column k % grid = y) →
  // logits [B, 2, X, Y, Z]; output conv channel c is class c / Z at height c % Z.
  torch::Tensor forward(const torch::Tensor& tokens);

  torch::nn::Sequential project{nullptr};
  torch::nn::Conv2d conv_in{nullptr};
  ResBlock mid_block1{nullptr}, mid_block2{nullptr};
  SpatialAttention mid_attention{nullptr};
  // levels[k]: the blocks at level k (coarsest first); upsample[k]: the conv after the ×2 nearest
  // upsampling from level k to k+1.
  torch::nn::ModuleList levels{nullptr}, upsample{nullptr};
  torch::nn::GroupNorm norm_out{nullptr};
  torch::nn::Conv2d conv_out{nullptr};
  torch::Tensor voxel_prior;  // [X, Y, Z], added to the occupied logit (undefined unless configured)

 private:
  OccupancyDecoderConfig config_;
  std::vector<std::array<int64_t, 2>> level_sizes_;  // (H, W) of each level
};
TORCH_MODULE(OccupancyDecoder);

// Starts decoder.voxel_prior at log(w_o·f / (w_f·(1 − f))) per voxel, f = (occupied + 1) / (grids + 2)
// from `occupied` [X, Y, Z] counts over `grids` train grids: with the decoder's own logits at 0,
// p(occupied) ≥ occupied_threshold exactly where f ≥ ½. An Error when the decoder has no voxel
// prior or the counts have another shape.
void set_voxel_prior(OccupancyDecoderImpl& decoder, const torch::Tensor& occupied, int64_t grids,
                     const OccupancyLossConfig& loss);

struct OccupancyLoss {
  torch::Tensor ce, bce, total;  // bce = 0 when the batch has no occupied voxel (§6.1 guard)
};

// The decision threshold on softmax p(occupied) that the loss's class weights call for: the CE
// weighs occupied voxels w_o and free ones w_f, so the decoder learns q = w_o·p / (w_o·p + w_f·(1 − p))
// for a true p(occupied), and p ≥ ½ is q ≥ w_o / (w_o + w_f): 0.99 for the released weights.
double occupied_threshold(const OccupancyLossConfig& config);

// §6.1 loss. logits [B, 2, X, Y, Z]; target [B, X, Y, Z] integer (1 = occupied, 0 = free).
// L_CE: cross-entropy over every voxel with class weights [free_weight, occupied_weight], as a
// weighted mean. L_BCE: every occupied voxel of the batch plus a uniformly random subset of
// min(free_per_occupied · #occupied, #free) free voxels, drawn with `generator` (a CPU generator);
// BCE-with-logits of both logits against the one-hot target, averaged. `share`: this rank's rows
// of a distributed micro-batch (loss_share.h); the free voxels are drawn over the whole batch's.
OccupancyLoss occupancy_loss(const torch::Tensor& logits, const torch::Tensor& target,
                             const OccupancyLossConfig& config, torch::Generator& generator,
                             const LossShare& share = {});

}  // namespace sgdrive::world_model
