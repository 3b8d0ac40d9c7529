#include "model/planner/sgdrive_planner.h"

#include <map>

#include "common/error.h"

namespace sgdrive::planner {

namespace nn = torch::nn;
using world_model::QueryGroup;

namespace {

// §8.2 encoder / decoder MLP: Linear(in → hidden) → GELU → LayerNorm → Linear(hidden → out).
nn::Sequential gelu_mlp(int64_t in, int64_t hidden, int64_t out) {
  return nn::Sequential(nn::Linear(in, hidden), nn::GELU(), nn::LayerNorm(nn::LayerNormOptions({hidden})),
                        nn::Linear(hidden, out));
}

// [B, W] → [B, L, W].
torch::Tensor broadcast_tokens(const torch::Tensor& x, int64_t tokens) {
  return x.unsqueeze(1).expand({x.size(0), tokens, x.size(1)});
}

}  // namespace

SGDrivePlannerImpl::SGDrivePlannerImpl(const PlannerConfig& c) : config(c), schedule(c.diffusion_steps) {
  const int64_t w = c.width;
  feature_encoder = register_module("feature_encoder", nn::Linear(c.cond_dim, w));
  his_traj_encoder = register_module("his_traj_encoder", gelu_mlp(c.history_dim, c.mlp_hidden, w));
  ego_status_encoder = register_module("ego_status_encoder", gelu_mlp(c.status_dim, c.mlp_hidden, w));
  action_proj = register_module("action_proj", nn::Linear(3, w));
  action_mlp = register_module("action_mlp", nn::Sequential(nn::Linear(2 * w, w), nn::SiLU(), nn::Linear(w, w)));
  position_embedding = register_parameter("position_embedding", torch::randn({c.poses, w}) * 0.02);
  fusion_projector = register_module("fusion_projector", nn::Linear(3 * w, w));
  t_embedder = register_module("t_embedder", TimestepEmbedder(c));
  blocks = register_module("blocks", nn::ModuleList());
  for (int i = 0; i < c.layers; ++i) blocks->push_back(DitBlock(c, /*cross_attention=*/i % 2 == 1));
  final_layer = register_module("final_layer", FinalLayer(c));
  action_decoder = register_module("action_decoder", gelu_mlp(c.output_dim, c.mlp_hidden, 3));
  if (c.init_mode == InitMode::kLearnedPrior)
    prior_projection = register_module("prior_projection", nn::Linear(2 * w, int64_t(c.poses) * 3));
}

void SGDrivePlannerImpl::check_inputs(const PlannerInputs& in) const {
  require(in.status.defined() && in.status.dim() == 2 && in.status.size(1) == config.status_dim,
          "planner inputs: status must be [B, {}]", config.status_dim);
  const int64_t b = in.status.size(0);
  require(in.history.defined() && in.history.dim() == 2 && in.history.size(0) == b &&
              in.history.size(1) == config.history_dim,
          "planner inputs: history must be [{}, {}]", b, config.history_dim);
  for (QueryGroup g : config.condition_groups) {
    const torch::Tensor& s = in.states[g];
    const char* name = world_model::query_group_name(g);
    require(s.defined(), "planner inputs: query group '{}' is missing (condition_groups names it)", name);
    require(s.dim() == 3 && s.size(0) == b && s.size(1) > 0 && s.size(2) == config.cond_dim,
            "planner inputs: query group '{}' must be [{}, tokens > 0, {}]", name, b, config.cond_dim);
  }
}

PlannerContext SGDrivePlannerImpl::context(const PlannerInputs& in) {
  check_inputs(in);
  std::map<QueryGroup, torch::Tensor> encoded;  // E of each condition group, [B, tokens, W]
  std::vector<torch::Tensor> all;
  for (QueryGroup g : config.condition_groups) all.push_back(encoded[g] = feature_encoder(in.states[g]));
  PlannerContext ctx;
  ctx.history_feature = his_traj_encoder->forward(in.history);
  ctx.condition_mean = torch::cat(all, 1).mean(1);
  ctx.ego_feature = ego_status_encoder->forward(in.status);
  const auto key_groups = config.cross_key_groups();
  for (size_t layer = 0; layer < key_groups.size(); ++layer) {
    std::vector<torch::Tensor> tokens;
    for (QueryGroup g : key_groups[layer]) tokens.push_back(encoded.at(g));
    ctx.cross.push_back(blocks[2 * layer + 1]->as<DitBlock>()->attention->keys_values(torch::cat(tokens, 1)));
  }
  return ctx;
}

torch::Tensor SGDrivePlannerImpl::action_features(const torch::Tensor& noisy_actions, const torch::Tensor& t) {
  const int64_t poses = noisy_actions.size(1);
  const torch::Tensor tau = timestep_sinusoid(t, config.width, /*cos_first=*/false, /*shift=*/0);
  const torch::Tensor joint = torch::cat({action_proj(noisy_actions), broadcast_tokens(tau, poses)}, -1);
  return action_mlp->forward(joint) + position_embedding.unsqueeze(0);
}

torch::Tensor SGDrivePlannerImpl::forward(const torch::Tensor& noisy_actions, const torch::Tensor& t,
                                          const PlannerContext& ctx) {
  const int64_t b = ctx.batch(), poses = config.poses;
  require(noisy_actions.dim() == 3 && noisy_actions.size(0) == b && noisy_actions.size(1) == poses &&
              noisy_actions.size(2) == 3,
          "planner: noisy actions must be [{}, {}, 3]", b, poses);
  require(t.dim() == 1 && t.size(0) == b, "planner: timesteps must be [{}]", b);
  torch::Tensor x = fusion_projector(torch::cat({broadcast_tokens(ctx.history_feature, poses),
                                                 broadcast_tokens(ctx.condition_mean, poses),
                                                 action_features(noisy_actions, t)},
                                                -1));
  const torch::Tensor c = t_embedder(t) + ctx.ego_feature;
  const vlm::RopeTables rope = vlm::rope_tables(torch::arange(poses).unsqueeze(0), config.head_dim(), config.rope_theta);
  for (size_t i = 0; i < blocks->size(); ++i) {
    auto block = blocks[i]->as<DitBlock>();
    x = block->forward(x, c, rope, block->cross_attention ? &ctx.cross[i / 2] : nullptr);
  }
  return action_decoder->forward(final_layer(x, c));
}

torch::Tensor SGDrivePlannerImpl::learned_prior(const PlannerContext& ctx) {
  require(!prior_projection.is_empty(), "planner: learned_prior needs init_mode 'learned_prior'");
  return prior_projection(torch::cat({ctx.condition_mean, ctx.history_feature}, -1)).view({ctx.batch(), config.poses, 3});
}

PlannerLoss SGDrivePlannerImpl::loss(const PlannerInputs& in, const torch::Tensor& future, const BatchRows& rows) {
  const PlannerContext ctx = context(in);
  const int64_t b = ctx.batch(), of = rows.of > 0 ? rows.of : b;
  require(future.dim() == 3 && future.size(0) == b && future.size(1) == config.poses && future.size(2) == 3,
          "planner loss: the future must be [{}, {}, 3]", b, config.poses);
  require(rows.begin >= 0 && rows.begin + b <= of, "planner loss: rows {}..{} do not lie in a batch of {}", rows.begin,
          rows.begin + b - 1, of);
  // Torch's default generator, as randint and randn_like draw: the whole batch's t, then its ε.
  const torch::Tensor t = torch::randint(0, config.diffusion_steps, {of}, torch::kLong).narrow(0, rows.begin, b);
  const torch::Tensor noise = batch_normal({b, config.poses, 3}, rows, c10::nullopt, future.options());
  const torch::Tensor eps_hat = forward(q_sample(schedule, future, t, noise), t, ctx);
  PlannerLoss out;
  out.total = out.epsilon = (eps_hat - noise).pow(2).mean();
  if (config.init_mode == InitMode::kLearnedPrior) {
    out.prior = (learned_prior(ctx) - future).abs().mean();
    out.total = out.epsilon + config.prior_loss_weight * out.prior;
  }
  return out;
}

DdimChain SGDrivePlannerImpl::sample_chain(const PlannerContext& ctx, const SamplerOptions& options,
                                           at::Generator generator) {
  torch::NoGradGuard no_grad;
  const int64_t b = ctx.batch();
  const torch::Tensor noise = batch_normal({b, config.poses, 3}, options.rows, generator, ctx.ego_feature.options());
  std::vector<int64_t> timesteps = ddim_timesteps(config.diffusion_steps, config.ddim_steps);
  torch::Tensor start = noise;
  if (config.init_mode == InitMode::kLearnedPrior) {
    timesteps = truncated_timesteps(timesteps, config.t_trunc);
    start = q_sample(schedule, learned_prior(ctx), torch::full({b}, int64_t(config.t_trunc), torch::kLong), noise);
  }
  const Denoiser denoiser = [&](const torch::Tensor& x, int64_t t) {
    return forward(x, torch::full({b}, t, torch::kLong), ctx);
  };
  return ddim_sample(schedule, timesteps, start, denoiser, options, generator);
}

torch::Tensor SGDrivePlannerImpl::sample(const PlannerInputs& inputs, at::Generator generator) {
  torch::NoGradGuard no_grad;
  SamplerOptions options;
  options.eta = config.eta;
  return sample_chain(context(inputs), options, generator).result();
}

}  // namespace sgdrive::planner
