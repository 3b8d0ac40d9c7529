#include "model/world_model/occupancy_head.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "model/world_model/world_queries.h"

namespace sgdrive::world_model {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

nn::GroupNorm decoder_group_norm(int64_t channels) {
  return nn::GroupNorm(nn::GroupNormOptions(channels > 32 ? 32 : channels / 4, channels).eps(1e-6));
}

static nn::Conv2d conv(int64_t in, int64_t out, int64_t kernel) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, kernel).padding(kernel / 2));
}

ResBlockImpl::ResBlockImpl(int64_t in, int64_t out) {
  norm1 = register_module("norm1", decoder_group_norm(in));
  conv1 = register_module("conv1", conv(in, out, 3));
  norm2 = register_module("norm2", decoder_group_norm(out));
  conv2 = register_module("conv2", conv(out, out, 3));
  if (in != out) shortcut = register_module("shortcut", conv(in, out, 1));
}

torch::Tensor ResBlockImpl::forward(const torch::Tensor& x) {
  torch::Tensor h = conv1->forward(F::silu(norm1->forward(x)));
  h = conv2->forward(F::silu(norm2->forward(h)));
  return (shortcut ? shortcut->forward(x) : x) + h;
}

SpatialAttentionImpl::SpatialAttentionImpl(int64_t c) {
  norm = register_module("norm", decoder_group_norm(c));
  q = register_module("q", conv(c, c, 1));
  k = register_module("k", conv(c, c, 1));
  v = register_module("v", conv(c, c, 1));
  proj = register_module("proj", conv(c, c, 1));
}

torch::Tensor SpatialAttentionImpl::forward(const torch::Tensor& x) {
  const int64_t B = x.size(0), C = x.size(1), H = x.size(2), W = x.size(3);
  const torch::Tensor h = norm->forward(x);
  const torch::Tensor queries = q->forward(h).view({B, C, H * W}).transpose(1, 2);  // [B, HW, C]
  const torch::Tensor keys = k->forward(h).view({B, C, H * W});                     // [B, C, HW]
  const torch::Tensor values = v->forward(h).view({B, C, H * W});
  const torch::Tensor weights = torch::softmax(torch::bmm(queries, keys) / std::sqrt(static_cast<double>(C)), 2);
  const torch::Tensor out = torch::bmm(values, weights.transpose(1, 2)).view({B, C, H, W});
  return x + proj->forward(out);
}

OccupancyDecoderImpl::OccupancyDecoderImpl(int64_t d, const OccupancyDecoderConfig& c, double linear_init_std) : config_(c) {
  const int64_t levels_count = static_cast<int64_t>(c.channels.size());
  project = register_module(
      "project", nn::Sequential(nn::Linear(d, d), nn::LayerNorm(nn::LayerNormOptions({d})), nn::ReLU(),
                                nn::Linear(d, d), nn::LayerNorm(nn::LayerNormOptions({d})), nn::ReLU(),
                                nn::Linear(d, c.token_channels)));
  conv_in = register_module("conv_in", conv(c.token_channels, c.channels[0], 3));
  mid_block1 = register_module("mid_block1", ResBlock(c.channels[0], c.channels[0]));
  mid_attention = register_module("mid_attention", SpatialAttention(c.channels[0]));
  mid_block2 = register_module("mid_block2", ResBlock(c.channels[0], c.channels[0]));

  levels = register_module("levels", nn::ModuleList());
  upsample = register_module("upsample", nn::ModuleList());
  int64_t width = c.channels[0];
  for (int64_t k = 0; k < levels_count; ++k) {
    const bool attend =
        std::find(c.attention_levels.begin(), c.attention_levels.end(), static_cast<int>(k)) != c.attention_levels.end();
    nn::Sequential level;
    for (int b = 0; b < c.res_blocks; ++b) {
      level->push_back(ResBlock(width, c.channels[k]));
      width = c.channels[k];
      if (attend) level->push_back(SpatialAttention(width));
    }
    levels->push_back(level);
    if (k + 1 < levels_count) upsample->push_back(conv(width, width, 3));
    // Level k's size: the output size halved once per level above it, rounded up (§6.1 [D]); the
    // coarsest level runs at the token grid.
    const int64_t halvings = levels_count - 1 - k;
    level_sizes_.push_back(k == 0 ? std::array<int64_t, 2>{c.token_grid, c.token_grid}
                                  : std::array<int64_t, 2>{(c.out_x + (1 << halvings) - 1) >> halvings,
                                                           (c.out_y + (1 << halvings) - 1) >> halvings});
  }
  norm_out = register_module("norm_out", decoder_group_norm(width));
  conv_out = register_module("conv_out", conv(width, 2 * c.out_z, 3));
  if (c.voxel_prior) voxel_prior = register_parameter("voxel_prior", torch::zeros({c.out_x, c.out_y, c.out_z}));
  init_world_weights(*this, linear_init_std);
}

// Zero-pads or crops the bottom / right of x [B, C, H, W] to `size` (§6.1 "pad or crop").
static torch::Tensor fit_to(const torch::Tensor& x, const std::array<int64_t, 2>& size) {
  const int64_t dh = size[0] - x.size(2), dw = size[1] - x.size(3);
  return F::pad(x, F::PadFuncOptions({0, dw, 0, dh}));  // negative padding crops
}

torch::Tensor OccupancyDecoderImpl::forward(const torch::Tensor& tokens) {
  const int64_t B = tokens.size(0), G = config_.token_grid;
  require(tokens.dim() == 3 && tokens.size(1) == G * G, "occupancy decoder: expected [B, {}, d] scene tokens", G * G);
  // Row-major token map: [B, G·G, C] → [B, G, G, C] → NCHW with H = x (forward), W = y.
  torch::Tensor h = project->forward(tokens).view({B, G, G, config_.token_channels}).permute({0, 3, 1, 2});
  h = conv_in->forward(h.contiguous());
  h = mid_block2->forward(mid_attention->forward(mid_block1->forward(h)));
  for (size_t k = 0; k < levels->size(); ++k) {
    h = levels[k]->as<nn::Sequential>()->forward(h);
    if (k + 1 < levels->size()) {
      h = F::interpolate(h, F::InterpolateFuncOptions().scale_factor(std::vector<double>{2, 2}).mode(torch::kNearest));
      h = upsample[k]->as<nn::Conv2d>()->forward(fit_to(h, level_sizes_[k + 1]));
    }
  }
  h = fit_to(h, {config_.out_x, config_.out_y});
  h = conv_out->forward(F::silu(norm_out->forward(h)));  // [B, 2·Z, X, Y], channel = class·Z + z
  const torch::Tensor logits = h.view({B, 2, config_.out_z, config_.out_x, config_.out_y}).permute({0, 1, 3, 4, 2});
  if (!voxel_prior.defined()) return logits;
  return logits + torch::stack({torch::zeros_like(voxel_prior), voxel_prior}).unsqueeze(0);
}

void set_voxel_prior(OccupancyDecoderImpl& decoder, const torch::Tensor& occupied, int64_t grids,
                     const OccupancyLossConfig& loss) {
  require(decoder.voxel_prior.defined(), "voxel prior: the occupancy decoder has none (occupancy.voxel_prior is off)");
  const auto& grid = decoder.voxel_prior;
  require(occupied.sizes() == grid.sizes(), "voxel prior: the counts must be [{}, {}, {}], the decoder's grid", grid.size(0),
          grid.size(1), grid.size(2));
  torch::NoGradGuard no_grad;
  const torch::Tensor f = (occupied.to(torch::kFloat64) + 1) / double(grids + 2);
  const torch::Tensor log_odds = torch::log(loss.occupied_weight * f) - torch::log(loss.free_weight * (1 - f));
  decoder.voxel_prior.copy_(log_odds.to(decoder.voxel_prior.dtype()));
}

double occupied_threshold(const OccupancyLossConfig& c) { return c.occupied_weight / (c.occupied_weight + c.free_weight); }

OccupancyLoss occupancy_loss(const torch::Tensor& logits, const torch::Tensor& target, const OccupancyLossConfig& c,
                             torch::Generator& generator, const LossShare& share) {
  require(logits.dim() == 5 && logits.size(1) == 2 && target.dim() == 4 && target.size(0) == logits.size(0) &&
              target.size(1) == logits.size(2) && target.size(2) == logits.size(3) && target.size(3) == logits.size(4),
          "occupancy loss: logits must be [B, 2, X, Y, Z] and target [B, X, Y, Z]");
  const torch::Tensor labels_cpu = target.reshape({-1}).to(torch::kCPU, torch::kLong);
  require(((labels_cpu == 0) | (labels_cpu == 1)).all().item<bool>(), "occupancy loss: target values must be 0 or 1");
  const torch::Tensor labels = labels_cpu.to(logits.device());
  OccupancyLoss loss;
  const torch::Tensor class_weights = torch::tensor({c.free_weight, c.occupied_weight}, logits.options());
  const torch::Tensor rows = logits.permute({0, 2, 3, 4, 1}).reshape({-1, 2});  // one per voxel, as labels
  loss.ce = shared_cross_entropy(rows, labels, class_weights, share);

  // The BCE subset is drawn over the whole batch's free voxels, in rank order; each rank keeps its own.
  const torch::Tensor occupied = (labels_cpu == 1).nonzero().view({-1}), free = (labels_cpu == 0).nonzero().view({-1});
  int64_t all_occupied = 0, all_free = 0, free_before = 0;
  const std::vector<std::vector<int64_t>> counts = share.every_rank({occupied.size(0), free.size(0)});
  for (size_t r = 0; r < counts.size(); ++r) {
    all_occupied += counts[r][0];
    all_free += counts[r][1];
    if (int(r) < share.rank) free_before += counts[r][1];
  }
  if (all_occupied == 0) {
    loss.bce = torch::zeros({}, logits.options());  // §6.1 guard: an empty BCE would be NaN
  } else {
    const int64_t picked = std::min(static_cast<int64_t>(std::floor(c.free_per_occupied * all_occupied)), all_free);
    const torch::Tensor drawn = torch::randperm(all_free, generator, torch::kLong).narrow(0, 0, picked);
    const torch::Tensor mine = drawn.masked_select((drawn >= free_before) & (drawn < free_before + free.size(0)));
    const torch::Tensor voxels = torch::cat({occupied, free.index_select(0, mine - free_before)}).to(logits.device());
    const torch::Tensor one_hot = F::one_hot(labels.index_select(0, voxels), 2).to(logits.scalar_type());
    const torch::Tensor bce = F::binary_cross_entropy_with_logits(
        rows.index_select(0, voxels), one_hot, F::BinaryCrossEntropyWithLogitsFuncOptions().reduction(torch::kSum));
    loss.bce = share.divide(bce, 2.0 * double(all_occupied + picked));  // the mean over both logits
  }
  loss.total = loss.ce + loss.bce;
  return loss;
}

}  // namespace sgdrive::world_model
