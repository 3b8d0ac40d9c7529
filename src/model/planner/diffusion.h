// The planner's diffusion process (docs/reference/sgdrive.md §8.4): the DDPM cosine schedule, forward noising for
// the ε-prediction loss, and the DDIM sampler with its clamped x̂0 and clipped noise.
//
//   DiffusionSchedule schedule(100);
//   DdimChain chain = ddim_sample(schedule, ddim_timesteps(100, 5), torch::randn({B, 8, 3}),
//                                 [&](const torch::Tensor& x, int64_t t) { return eps_model(x, t); },
//                                 SamplerOptions{}, generator);
#pragma once

#include <torch/torch.h>

#include <functional>
#include <vector>

namespace sgdrive::planner {

// §8.4: iDDPM cosine schedule (s = 0.008): β_t = min(1 − f((t+1)/T)/f(t/T), 0.999) with
// f(u) = cos²((u + s)/(1 + s)·π/2), and ᾱ_t = Π_{i≤t} (1 − β_i), t = 0 … T−1.
class DiffusionSchedule {
 public:
  explicit DiffusionSchedule(int steps);
  int steps() const { return int(alpha_bar_.size()); }
  double alpha_bar(int64_t t) const;  // ᾱ_t; t < 0 gives 1 (the clean end of the last DDIM step)
  torch::Tensor alpha_bar(const torch::Tensor& t) const;  // int64 [B] → float32 [B]

 private:
  std::vector<double> alpha_bar_;
  torch::Tensor alpha_bar_table_;  // float32 [T]
};

// A_t = √ᾱ_t·A0 + √(1−ᾱ_t)·ε, with t int64 [B] and x0, noise [B, ...].
torch::Tensor q_sample(const DiffusionSchedule& schedule, const torch::Tensor& x0, const torch::Tensor& t,
                       const torch::Tensor& noise);

// The DDIM timesteps with diffusers' "leading" spacing: k·(T / steps) for k = steps−1 … 0, so
// T = 100, 5 steps gives [80, 60, 40, 20, 0] (§8.4). Each step goes from timesteps[i] to
// timesteps[i+1] (ᾱ_prev = 1 after the last).
std::vector<int64_t> ddim_timesteps(int train_steps, int ddim_steps);
// learned_prior (§11 init_mode): the chain starts at t_trunc and continues over the timesteps
// below it: t_trunc = 20 on [80, 60, 40, 20, 0] gives [20, 0].
std::vector<int64_t> truncated_timesteps(const std::vector<int64_t>& timesteps, int64_t t_trunc);

// ᾱ_prev of step i of a chain over `timesteps`: ᾱ of timesteps[i+1], 1 after the last step.
double alpha_bar_prev(const DiffusionSchedule& schedule, const std::vector<int64_t>& timesteps, size_t i);

// One DDIM step x_t → x_prev without its noise (§8.4 steps 1–3): x̂0 = (x − √(1−ᾱ)·ε̂)/√ᾱ clamped
// to [−1, 1]; ε recomputed from the clamped x̂0; σ = η·√((1−ᾱ_prev)/(1−ᾱ)·(1−ᾱ/ᾱ_prev)) floored at
// 1e-10; mean = √ᾱ_prev·x̂0 + √max(0, 1−ᾱ_prev−σ²)·ε. The step's noise scale is max(σ, min_std).
struct DdimTransition {
  torch::Tensor mean;
  double std = 0;
};
DdimTransition ddim_transition(const torch::Tensor& x, const torch::Tensor& eps_hat, double alpha_bar,
                               double alpha_bar_prev, double eta, double min_std);

// Where a batch lies in a larger one, for its random draws: they are drawn for all `of` rows and
// rows begin .. begin + B - 1 kept, so a rank's share of a distributed micro-batch
// (train/trainer.h) gets the numbers the whole batch would. of = 0: the batch is the whole one.
struct BatchRows {
  int64_t begin = 0, of = 0;
};
// N(0, I) of `shape` [B, ...] as rows `rows` of a batch of rows.of (B when 0) would draw it, from
// `generator` (nullopt: torch's default one).
torch::Tensor batch_normal(const std::vector<int64_t>& shape, const BatchRows& rows,
                           c10::optional<at::Generator> generator, const torch::TensorOptions& options);

struct SamplerOptions {
  double eta = 1;         // 0: deterministic (no noise is drawn)
  double min_std = 1e-4;  // noise floor per step (§8.4 step 4; §9.4 rollouts use 0.04)
  double noise_clip = 1;  // z clipped to ±noise_clip (§8.4: 1; §9.4 rollouts: 5)
  BatchRows rows;         // the batch's place in a larger one, for every draw of the chain
};

// ε̂ of the model for the states x [B, ...] at timestep t.
using Denoiser = std::function<torch::Tensor(const torch::Tensor& x, int64_t t)>;

struct DdimChain {
  std::vector<int64_t> timesteps;     // the timestep of each model call
  std::vector<torch::Tensor> states;  // start state, then one per step; the last is clamped to [−1, 1]
  const torch::Tensor& result() const { return states.back(); }
};

// Runs DDIM from `start` (the state at timesteps[0]) over `timesteps`: per step
// x ← mean + max(σ, min_std)·clip(z) with z ~ N(0, I) from `generator` (§8.4 step 4); no noise
// when eta = 0.
DdimChain ddim_sample(const DiffusionSchedule& schedule, const std::vector<int64_t>& timesteps,
                      const torch::Tensor& start, const Denoiser& denoiser, const SamplerOptions& options,
                      at::Generator generator);

}  // namespace sgdrive::planner
