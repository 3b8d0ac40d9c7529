// A run's checkpoint: everything `--resume` needs to continue bit for bit (issue 5 "Stage-1
// training"). RUN/step-<N>/ holds
//   model.safetensors      every parameter and buffer under its module path (e.g. mlp.0.weight)
//   optimizer.safetensors  AdamW's optimizer.<param>.exp_avg / .exp_avg_sq; metadata
//                          optimizer.<param>.step = the parameter's update count
//   state.json             step, samples consumed from the data order, torch's CPU generator
//   config.json            the run's configuration, verbatim
// The folder is written under a temporary name and renamed; RUN/latest (written atomically, last)
// names the newest complete one, so a killed run leaves the previous checkpoint intact.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>

namespace sgdrive {

struct TrainState {
  int64_t step = 0;          // optimiser updates done
  int64_t samples_seen = 0;  // position in the DataOrder stream
};

// Writes RUN/step-<N>/, points RUN/latest at it and removes older step folders. Returns the folder.
std::string save_checkpoint(const std::string& run_dir, const torch::nn::Module& model,
                            const torch::optim::AdamW& optimizer, const TrainState& state,
                            const std::string& config_json);

// The folder RUN/latest names; an Error when the run has none or it is missing.
std::string latest_checkpoint(const std::string& run_dir);
bool has_checkpoint(const std::string& run_dir);

// Restores model, optimizer and torch's generator from latest_checkpoint(run_dir). Every missing
// file, tensor or field (and any tensor the model does not have) is an Error naming it.
TrainState load_checkpoint(const std::string& run_dir, torch::nn::Module& model, torch::optim::AdamW& optimizer);

// Weights only (inference), from a checkpoint folder.
void load_model_weights(const std::string& checkpoint_dir, torch::nn::Module& model);

// config.json of a checkpoint folder.
std::string checkpoint_config(const std::string& checkpoint_dir);

// A run's configuration and the name its errors go under: the file `config_path` if given, else
// (on resume) the run's own from its latest checkpoint, else "{}" (every default) under `defaults`.
struct RunConfigText {
  std::string json, where;
};
RunConfigText run_config_text(const std::string& config_path, bool resume, const std::string& run_dir,
                              const std::string& defaults);

}  // namespace sgdrive
