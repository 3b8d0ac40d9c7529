// The configuration, data and model of an SGDrive stage-1 run (torch side of stage1_train.h). A
// run config names its parts (VLM, world model, tokenizer presets or files), the camera tiling, the
// feature switches and one TrainConfig per stage. Presets: configs/sgdrive/<name>.json.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "features/image_objects.h"
#include "features/sample.h"
#include "features/world_heads_eval.h"
#include "model/vlm/image_preprocess.h"
#include "model/vlm/vlm_config.h"
#include "model/world_model/sgdrive.h"
#include "model/world_model/world_model_config.h"
#include "scene/dataset.h"
#include "model/vlm/weights.h"
#include "text/tokenizer.h"
#include "train/train_config.h"

namespace sgdrive {

// The vision pretraining (features/image_objects.h, model/world_model/image_object_head.h; on in the
// tiny run configs, off in sgdrive-2b; not in the paper, whose tower is InternViT's pretrained one): before
// stage 1a the vision tower and projector learn, through a linear read-out (the model's own with
// agent.query_selection, else discarded afterwards), which agent each visual token shows and
// where it stands. Needs one tile per image, so that the cells are the tokens.
struct VisionPretrainingConfig {
  bool enabled = false;
  // Where its images come from: --vision-data when given, else this configs/world preset,
  // generated once into RUN/vision_world.sqlite, else (empty) the training data set's own split.
  std::string world;
  double max_range_m = 40;        // agents farther than this give no target
  double no_object_weight = 0.1;  // CE weight of the empty cells
  TrainConfig train;
};
void read_config(ConfigReader& reader, VisionPretrainingConfig& config);

struct WorldRunConfig {
  std::string vlm = "tiny";          // configs/model preset or file
  std::string world_model = "tiny";  // configs/world_model preset or file
  std::string tokenizer = "tiny";    // configs/tokenizer preset, a tokenizer.json or a model directory
  std::string init_weights;          // optional: an InternVL3 safetensors folder loaded into the VLM
  vlm::TilingConfig tiling;          // tile_size must be the vision tower's image size
  FeatureConfig features;            // its query counts come from the world model
  bool qa = true;                    // stage 1a trains on the frames' QA pairs too (§9.1)
  VisionPretrainingConfig vision_pretraining;
  bool run_stage1a = true;           // false: 1b starts from the initial (or init_weights) VLM
  TrainConfig stage1a, stage1b;
  nlohmann::json stage2;             // the planner run's config (planner_run.h), for `train planner`
  nlohmann::json stage3;             // the RL run's config (rft_run.h), for `train rft`

  // Resolved from the names above by parse_world_run_config. The LLM's vocabulary holds every id
  // of the tokenizer with SGDrive's tokens added (docs/reference/sgdrive.md §3): a pretrained model's grows.
  vlm::VlmConfig vlm_config;
  world_model::WorldModelConfig world_config;
};
void read_config(ConfigReader& reader, WorldRunConfig& config);
// `text`: the JSON of a run config; `where` names it in errors. Checks that the parts fit together.
// `read_tokenizer` = false leaves the vocabulary the VLM config's, without reading the tokenizer
// (a model of random weights fed synthetic ids, as `bench train` runs).
WorldRunConfig parse_world_run_config(const std::string& text, const std::string& where, bool read_tokenizer = true);
// The JSON text of a preset name or a file.
std::string world_run_config_text(const std::string& name_or_path, std::string& where);

// The samples of `split` (max_samples of them, evenly spaced over the split, when > 0), built on
// `threads` threads.
std::vector<WorldSample> load_world_samples(const Dataset& data, const std::string& split,
                                            const FeatureConfig& features, int threads, int64_t max_samples = 0);

// The vision pretraining's examples: the current-frame image of each scene of `split` (see
// load_world_samples for max_samples) with its cells at the tower's token grid.
std::vector<ImageObjectExample> load_image_object_examples(const Dataset& data, const std::string& split,
                                                           const WorldRunConfig& config, int threads,
                                                           int64_t max_samples = 0);

// The run config's `tokenizer` with SGDrive's six query tokens added (docs/reference/sgdrive.md §3).
Tokenizer sgdrive_tokenizer(const std::string& name_or_path);

// The network of a run config, initialised from stage1b.seed, then init_weights loaded into the
// VLM when set and `report` is given (their vocabulary grown to the tokenizer's, checkpoint tensors
// the network lacks skipped): `report` says what was loaded, grown and skipped.
world_model::SGDrive make_sgdrive(const WorldRunConfig& config, vlm::LoadReport* report = nullptr);

// RUN/init_weights.json: where a run's initial VLM weights came from, which checkpoint tensors were
// loaded, grown or ignored, and which of the network's parameters are new.
void write_init_report(const std::string& path, const std::string& source, const vlm::LoadReport& report,
                       const world_model::SGDrive& model);

// How a run config turns samples into batches; `queries` false gives the text-only (1a) format.
world_model::BatchFormat batch_format(const WorldRunConfig& config, const Tokenizer& tokenizer, bool queries);

// A finished stage-1 run: its config and the stage-1b weights (eval mode).
struct WorldRun {
  WorldRunConfig config;
  Tokenizer tokenizer;
  world_model::SGDrive model{nullptr};
  DetectionThresholds thresholds;  // RUN/detection_thresholds.json, calibrated after stage 1b
};
WorldRun load_world_run(const std::string& run_dir);

}  // namespace sgdrive
