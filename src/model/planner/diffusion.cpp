#include "model/planner/diffusion.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace sgdrive::planner {

namespace {

constexpr double kCosineOffset = 0.008;  // iDDPM s (§8.4)
constexpr double kMaxBeta = 0.999;       // β clipping (§8.4)

double cosine_f(double u) {
  const double c = std::cos((u + kCosineOffset) / (1 + kCosineOffset) * M_PI / 2);
  return c * c;
}

}  // namespace

DiffusionSchedule::DiffusionSchedule(int steps) {
  require(steps >= 2, "diffusion schedule: {} steps, need at least 2", steps);
  double product = 1;
  for (int t = 0; t < steps; ++t) {
    const double beta = std::min(1 - cosine_f(double(t + 1) / steps) / cosine_f(double(t) / steps), kMaxBeta);
    product *= 1 - beta;
    alpha_bar_.push_back(product);
  }
  alpha_bar_table_ = torch::tensor(alpha_bar_, torch::kDouble).to(torch::kFloat);
}

double DiffusionSchedule::alpha_bar(int64_t t) const {
  require(t < steps(), "diffusion schedule: timestep {} is beyond the {} steps", t, steps());
  return t < 0 ? 1.0 : alpha_bar_[t];
}

torch::Tensor DiffusionSchedule::alpha_bar(const torch::Tensor& t) const { return alpha_bar_table_.index_select(0, t); }

torch::Tensor q_sample(const DiffusionSchedule& schedule, const torch::Tensor& x0, const torch::Tensor& t,
                       const torch::Tensor& noise) {
  std::vector<int64_t> shape(x0.dim(), 1);
  shape[0] = x0.size(0);
  const torch::Tensor a = schedule.alpha_bar(t).view(shape);
  return a.sqrt() * x0 + (1 - a).sqrt() * noise;
}

std::vector<int64_t> ddim_timesteps(int train_steps, int ddim_steps) {
  require(ddim_steps >= 1 && ddim_steps <= train_steps, "DDIM: {} steps over {} training steps", ddim_steps,
          train_steps);
  const int ratio = train_steps / ddim_steps;
  std::vector<int64_t> timesteps;
  for (int k = ddim_steps - 1; k >= 0; --k) timesteps.push_back(int64_t(k) * ratio);
  return timesteps;
}

std::vector<int64_t> truncated_timesteps(const std::vector<int64_t>& timesteps, int64_t t_trunc) {
  std::vector<int64_t> out = {t_trunc};
  for (int64_t t : timesteps)
    if (t < t_trunc) out.push_back(t);
  return out;
}

double alpha_bar_prev(const DiffusionSchedule& schedule, const std::vector<int64_t>& timesteps, size_t i) {
  return schedule.alpha_bar(i + 1 < timesteps.size() ? timesteps[i + 1] : -1);
}

DdimTransition ddim_transition(const torch::Tensor& x, const torch::Tensor& eps_hat, double alpha_bar,
                               double alpha_bar_prev, double eta, double min_std) {
  const torch::Tensor x0 = ((x - std::sqrt(1 - alpha_bar) * eps_hat) / std::sqrt(alpha_bar)).clamp(-1, 1);
  const torch::Tensor eps = (x - std::sqrt(alpha_bar) * x0) / std::sqrt(1 - alpha_bar);
  const double variance = (1 - alpha_bar_prev) / (1 - alpha_bar) * (1 - alpha_bar / alpha_bar_prev);
  const double sigma = std::max(eta * std::sqrt(std::max(0.0, variance)), 1e-10);
  const double direction = std::sqrt(std::max(0.0, 1 - alpha_bar_prev - sigma * sigma));
  return {std::sqrt(alpha_bar_prev) * x0 + direction * eps, std::max(sigma, min_std)};
}

torch::Tensor batch_normal(const std::vector<int64_t>& shape, const BatchRows& rows,
                           c10::optional<at::Generator> generator, const torch::TensorOptions& options) {
  const int64_t b = shape.at(0), of = rows.of > 0 ? rows.of : b;
  require(rows.begin >= 0 && rows.begin + b <= of, "rows {}..{} do not lie in a batch of {}", rows.begin,
          rows.begin + b - 1, of);
  std::vector<int64_t> whole = shape;
  whole[0] = of;
  return torch::randn(whole, generator, options).narrow(0, rows.begin, b);
}

DdimChain ddim_sample(const DiffusionSchedule& schedule, const std::vector<int64_t>& timesteps,
                      const torch::Tensor& start, const Denoiser& denoiser, const SamplerOptions& options,
                      at::Generator generator) {
  require(!timesteps.empty(), "DDIM: no timesteps");
  DdimChain chain{timesteps, {start}};
  for (size_t i = 0; i < timesteps.size(); ++i) {
    const torch::Tensor& x = chain.states.back();
    const DdimTransition step = ddim_transition(x, denoiser(x, timesteps[i]), schedule.alpha_bar(timesteps[i]),
                                                alpha_bar_prev(schedule, timesteps, i), options.eta, options.min_std);
    torch::Tensor next = step.mean;
    if (options.eta > 0) {
      const torch::Tensor z = batch_normal(x.sizes().vec(), options.rows, generator, x.options());
      next = next + step.std * z.clamp(-options.noise_clip, options.noise_clip);
    }
    chain.states.push_back(next);
  }
  chain.states.back() = chain.states.back().clamp(-1, 1);
  return chain;
}

}  // namespace sgdrive::planner
