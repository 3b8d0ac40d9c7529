// A run's checkpoint: everything `--resume` needs to continue bit for bit.
// RUN/step-<N>/ holds
//   model.safetensors      every parameter and buffer under its module path (e.g. mlp.0.weight)
//   optimizer.safetensors  AdamW's optimizer.<param>.exp_avg / .exp_avg_sq; metadata
//                          optimizer.<param>.step = the parameter's update count
//   state.json             step, samples consumed from the data order, torch's CPU generator
//   config.json            the run's configuration, verbatim
//   ema.safetensors        the weight average (train.ema_decay > 0), same names as model.safetensors
// The folder is written under a temporary name and renamed; RUN/latest (written atomically, last)
// names the newest complete one, so a killed run leaves the previous checkpoint intact.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <map>
#include <string>

#include "train/sharded_adamw.h"

namespace sgdrive {

struct TrainState {
  int64_t step = 0;          // optimiser updates done
  int64_t samples_seen = 0;  // position in the DataOrder stream
};

inline constexpr const char* kAverageFile = "ema.safetensors";

// Writes RUN/step-<N>/ (`optimizer` from ShardedAdamW::gather_state, `average` as
// ema.safetensors when given), points RUN/latest at it and removes older step folders. Returns the
// folder.
std::string save_checkpoint(const std::string& run_dir, const torch::nn::Module& model,
                            const OptimizerState& optimizer, const TrainState& state,
                            const std::string& config_json,
                            const std::map<std::string, torch::Tensor>* average = nullptr);

// Held (RUN/.lock, flock) by the process that writes a run while it trains: a second process on
// the same folder, a --resume started while the run still goes, is an Error naming the folder
// rather than two writers mixing their checkpoints. The kernel releases it when the process
// ends, killed or not.
class RunLock {
 public:
  explicit RunLock(const std::string& run_dir);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

 private:
  int fd_ = -1;
};

// The folder RUN/latest names; an Error when the run has none or it is missing.
std::string latest_checkpoint(const std::string& run_dir);
bool has_checkpoint(const std::string& run_dir);

// Restores model, optimizer and torch's generator from latest_checkpoint(run_dir). Every missing
// file, tensor or field (and any tensor the model does not have) is an Error naming it.
TrainState load_checkpoint(const std::string& run_dir, torch::nn::Module& model, ShardedAdamW& optimizer);

// The weights inference runs, from a checkpoint folder: the average when the run kept one, else
// the trained weights.
void load_model_weights(const std::string& checkpoint_dir, torch::nn::Module& model);

// Every parameter and buffer of `model` by module path (e.g. mlp.0.weight).
std::map<std::string, torch::Tensor> named_tensors(const torch::nn::Module& model);
// Fills `targets` from a safetensors file: each must be there with its shape, and the file may
// hold nothing else (an Error naming the file and tensor otherwise).
void read_tensors_into(const std::string& path, const std::map<std::string, torch::Tensor>& targets);

// config.json of a checkpoint folder.
std::string checkpoint_config(const std::string& checkpoint_dir);

// On resume, whether `given` may replace the run's `stored` configuration: they may differ only
// in the fields of kResumableTrainFields (train/train_config.h), wherever they sit; otherwise an
// Error naming `where` and every other field that differs. Text that differs in layout only is
// the same configuration.
void require_resumable_config(const std::string& stored, const std::string& given, const std::string& where);

// A run's configuration and the name its errors go under: the file `config_path` if given, else
// (on resume) the run's own from its latest checkpoint, or RUN/config.json when it was killed
// before its first, else "{}" (every default) under `defaults`.
struct RunConfigText {
  std::string json, where;
};
RunConfigText run_config_text(const std::string& config_path, bool resume, const std::string& run_dir,
                              const std::string& defaults);

}  // namespace sgdrive
