#include "model/planner/diff_grpo.h"

#include <cmath>

#include "common/error.h"

namespace sgdrive::planner {

torch::Tensor group_advantages(const torch::Tensor& rewards) {
  require(rewards.dim() == 2 && rewards.size(1) >= 2, "DiffGRPO: rewards must be [scenes, group ≥ 2]");
  return (rewards - rewards.mean(1, true)) / (rewards.std(1, /*unbiased=*/true, true) + 1e-8);
}

torch::Tensor step_weights(int steps, double discount) {
  std::vector<float> w(steps);
  for (int k = 0; k < steps; ++k) w[k] = float(std::pow(discount, steps - 1 - k));
  return torch::tensor(w);
}

torch::Tensor gaussian_log_prob(const torch::Tensor& x, const torch::Tensor& mean, double std,
                                const DiffGrpoConfig& config) {
  const double s = std::max(std, config.log_prob_min_std);
  const torch::Tensor logp = -(x - mean).pow(2) / (2 * s * s) - std::log(s) - 0.5 * std::log(2 * M_PI);
  return logp.clamp(config.log_prob_min, config.log_prob_max).flatten(1).mean(1);
}

torch::Tensor chain_log_probs(SGDrivePlannerImpl& planner, const PlannerContext& ctx, const DdimChain& chain,
                              const DiffGrpoConfig& config) {
  const std::vector<int64_t>& t = chain.timesteps;
  require(chain.states.size() == t.size() + 1, "DiffGRPO: a chain of {} steps needs {} states", t.size(),
          t.size() + 1);
  const int64_t n = ctx.batch();
  const DiffusionSchedule& schedule = planner.schedule;
  std::vector<torch::Tensor> steps;
  if (planner.config.init_mode == InitMode::kLearnedPrior) {
    const double a = schedule.alpha_bar(t[0]);
    steps.push_back(gaussian_log_prob(chain.states[0], std::sqrt(a) * planner.learned_prior(ctx), std::sqrt(1 - a), config));
  }
  for (size_t i = 0; i < t.size(); ++i) {
    const torch::Tensor& x = chain.states[i];
    const torch::Tensor eps_hat = planner.forward(x, torch::full({n}, t[i], torch::kLong), ctx);
    const DdimTransition step = ddim_transition(x, eps_hat, schedule.alpha_bar(t[i]), alpha_bar_prev(schedule, t, i),
                                                config.rollout.eta, config.rollout.min_std);
    steps.push_back(gaussian_log_prob(chain.states[i + 1], step.mean, step.std, config));
  }
  return torch::stack(steps, 1);
}

DiffGrpoLoss diff_grpo_loss(const torch::Tensor& rollout_log_probs, const torch::Tensor& advantages,
                            const torch::Tensor& reference_log_probs, const DiffGrpoConfig& config) {
  require(rollout_log_probs.dim() == 2 && advantages.dim() == 1 && advantages.size(0) == rollout_log_probs.size(0),
          "DiffGRPO: log-probabilities [N, K] need advantages [N]");
  const torch::Tensor w = step_weights(int(rollout_log_probs.size(1)), config.step_discount);
  DiffGrpoLoss out;
  out.policy = -(rollout_log_probs * advantages.unsqueeze(1) * w.unsqueeze(0)).mean();
  out.behaviour_cloning = -reference_log_probs.mean();
  out.total = out.policy + config.bc_weight * out.behaviour_cloning;
  return out;
}

}  // namespace sgdrive::planner
