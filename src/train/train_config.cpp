#include "train/train_config.h"

#include <cmath>
#include <limits>

#include "common/error.h"

namespace sgdrive {

void read_config(ConfigReader& reader, TrainConfig& c) {
  constexpr int64_t kMaxSteps = int64_t(1) << 40;
  reader.get<int64_t>("steps", c.steps, 0, kMaxSteps);
  reader.get("epochs", c.epochs, 0.0, 1e6);
  reader.get("batch_size", c.batch_size, 1, 1 << 20);
  reader.get("grad_accumulation", c.grad_accumulation, 1, 1 << 16);
  reader.get("lr", c.lr, 0.0, 10.0);
  reader.get("min_lr", c.min_lr, 0.0, c.lr);
  reader.get("weight_decay", c.weight_decay, 0.0, 10.0);
  reader.get("beta1", c.beta1, 0.0, 0.999999);
  reader.get("beta2", c.beta2, 0.0, 0.999999);
  reader.get("eps", c.eps, 0.0, 1.0);
  reader.get("schedule", c.schedule);
  require(c.schedule == "cosine" || c.schedule == "constant", "{}: field 'schedule' = '{}': expected 'cosine' or 'constant'",
          reader.where(), c.schedule);
  reader.get<int64_t>("warmup_steps", c.warmup_steps, 0, kMaxSteps);
  reader.get("grad_clip_norm", c.grad_clip_norm, 0.0, 1e9);
  reader.get("ema_decay", c.ema_decay, 0.0, 0.999999999);
  reader.get("frozen", c.frozen);
  reader.get<uint64_t>("seed", c.seed, 0, std::numeric_limits<int64_t>::max());
  reader.get<int64_t>("log_interval", c.log_interval, 1, kMaxSteps);
  reader.get<int64_t>("eval_interval", c.eval_interval, 0, kMaxSteps);
  reader.get<int64_t>("checkpoint_interval", c.checkpoint_interval, 0, kMaxSteps);
  reader.get("checkpoint_minutes", c.checkpoint_minutes, 0.0, 1e6);
  require(c.steps > 0 || c.epochs > 0, "{}: 'steps' or 'epochs' must be positive", reader.where());
  reader.finish();
}

int64_t TrainConfig::total_steps(int64_t num_samples) const {
  if (steps > 0) return steps;
  require(num_samples > 0, "training: no samples");
  return std::max<int64_t>(1, int64_t(std::ceil(epochs * double(num_samples) / double(samples_per_step()))));
}

double learning_rate(const TrainConfig& c, int64_t step, int64_t total_steps) {
  if (step < c.warmup_steps) return c.lr * double(step + 1) / double(c.warmup_steps);
  if (c.schedule == "constant") return c.lr;
  const int64_t decay_steps = std::max<int64_t>(1, total_steps - c.warmup_steps);
  const double progress = std::min(1.0, double(step - c.warmup_steps) / double(decay_steps));
  return c.min_lr + 0.5 * (c.lr - c.min_lr) * (1 + std::cos(M_PI * progress));
}

}  // namespace sgdrive
