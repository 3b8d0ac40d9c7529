// The configuration and data of an ego-MLP run (torch side of ego_mlp_train.h).
#pragma once

#include <torch/torch.h>

#include <string>

#include "model/ego_mlp.h"
#include "scene/dataset.h"
#include "train/train_config.h"

namespace sgdrive {

struct EgoMlpRunConfig {
  EgoMlpConfig model;
  // NAVSIM's recipe: Adam (AdamW, weight decay 0), constant lr 1e-4, batch 64, L1. NAVSIM trains
  // on navtrain's ~100k scenes; the synthetic tiny train split has ~600, so more epochs (300,
  // about 3k steps) reach a comparable number of updates on a 2-core CPU in well under a minute.
  TrainConfig train = [] {
    TrainConfig t;
    t.epochs = 300;
    t.batch_size = 64;
    t.lr = 1e-4;
    t.schedule = "constant";
    t.log_interval = 10;
    t.eval_interval = 500;
    return t;
  }();
};
void read_config(ConfigReader& reader, EgoMlpRunConfig& config);
// `text` is the JSON of a config file ("{}" gives the defaults); `where` names it in errors.
EgoMlpRunConfig parse_ego_mlp_run_config(const std::string& text, const std::string& where);

// A split as tensors: features [N, 8] and target poses [N, P, 3] (the scenes' future trajectory).
struct EgoMlpData {
  torch::Tensor features, targets;
};
EgoMlpData load_ego_mlp_data(const Dataset& data, const std::string& split, int num_poses, int threads);

}  // namespace sgdrive
