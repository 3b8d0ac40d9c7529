// DiffGRPO, SGDrive's stage 3 (docs/reference/sgdrive.md §9.4, ReCogDrive's algorithm): G stochastic DDIM chains
// per scene, rewarded by the PDM score; the advantage normalised within the group and discounted
// per denoising step; a REINFORCE term on the Gaussian log-likelihood of every recorded transition
// under the current planner, plus a behaviour-cloning term on chains of the frozen stage-2 planner.
//
//   DdimChain chain = policy->sample_chain(ctx, config.rollout, generator);        // no gradient
//   torch::Tensor logp = chain_log_probs(*policy, ctx, chain, config);            // [N, K]
//   DiffGrpoLoss l = diff_grpo_loss(logp, group_advantages(rewards).flatten(), bc_logp, config);
#pragma once

#include <torch/torch.h>

#include "model/planner/sgdrive_planner.h"

namespace sgdrive::planner {

struct DiffGrpoConfig {
  int group_size = 8;  // G rollouts per scene
  // Rollouts: η = 1, per-step std floor 0.04, noise clipped to ±5 (x̂0 and the end clamped to ±1).
  SamplerOptions rollout = {1, 0.04, 5};
  double step_discount = 0.6;     // step k of K weighs its advantage by discount^(K−1−k)
  double log_prob_min_std = 0.1;  // std floor of the log-likelihood
  double log_prob_min = -5, log_prob_max = 2;  // per-element clamp of the log-likelihood
  double bc_weight = 0.1;         // L = L_pg + bc_weight·L_bc
};

// rewards [B, G] → (r − mean_G)/(std_G + 1e-8), std with Bessel's correction as torch.std.
torch::Tensor group_advantages(const torch::Tensor& rewards);

// [K] float: discount^(K−1−k) for k = 0 … K−1 (the last step weighs 1).
torch::Tensor step_weights(int steps, double discount);

// log N(x | mean, s²) with s = max(std, log_prob_min_std), per element clamped to
// [log_prob_min, log_prob_max], averaged over all dimensions but the first: [N].
torch::Tensor gaussian_log_prob(const torch::Tensor& x, const torch::Tensor& mean, double std,
                                const DiffGrpoConfig& config);

// [N, K]: the log-likelihood of each stochastic transition of `chain` (sampled with
// config.rollout for the N rows of `context`) under `planner`, with gradient. Each DDIM step is
// N(mean of ddim_transition, max(σ, min_std)²); with learned_prior the start is a transition too,
// N(√ᾱ_trunc·prior, 1 − ᾱ_trunc) (§8.4: the prior noised to t_trunc), so the policy gradient
// reaches the prior. A gaussian start is not the planner's and is not counted.
torch::Tensor chain_log_probs(SGDrivePlannerImpl& planner, const PlannerContext& context, const DdimChain& chain,
                              const DiffGrpoConfig& config);

struct DiffGrpoLoss {
  torch::Tensor total;               // policy + bc_weight · behaviour_cloning
  torch::Tensor policy;              // L_pg = −mean(logp · A · discount^(K−1−k))
  torch::Tensor behaviour_cloning;   // L_bc = −mean(logp of the reference chains)
};

// rollout_log_probs [N, K], advantages [N], reference_log_probs [M, K].
DiffGrpoLoss diff_grpo_loss(const torch::Tensor& rollout_log_probs, const torch::Tensor& advantages,
                            const torch::Tensor& reference_log_probs, const DiffGrpoConfig& config);

}  // namespace sgdrive::planner
