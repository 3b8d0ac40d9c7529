// Evaluation of the stage-1 world heads on held-out samples (the test
// split): the heads' outputs as plain predictions, scored by features/world_eval against the
// samples' targets, beside the trivial baselines (all-free occupancy, no detections, mean goal)
// and the train split's prior (majority occupancy).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "features/world_heads_eval.h"
#include "model/world_model/sgdrive.h"

namespace sgdrive {

// The heads' outputs of a batch forward as one WorldPrediction per sample: occupancy thresholded
// where the class-weighted decoder's p(occupied) means a true p ≥ ½ (w_o / (w_o + w_f) of the §6.1
// CE weights), every agent query with its box and class probabilities, the goal.
std::vector<WorldPrediction> world_predictions(world_model::SGDriveImpl& model, const world_model::WorldBatch& batch,
                                               const world_model::SGDriveOutput& output);

// The predictions of `samples` (trajectory chats with query blocks), `batch_size` at a time.
std::vector<WorldPrediction> predict_world(world_model::SGDriveImpl& model, const std::vector<WorldSample>& samples,
                                           const world_model::BatchFormat& format, int batch_size);

// The model's figures under their WorldEvaluator names (its detections at `thresholds`), the
// trivial baseline's (all-free, no detections, the mean goal: prior.goal) as "baseline_<name>" and
// the train prior's (prior_prediction) as "prior_<name>". With both agent groups, two t+n
// references (held_still) `horizon_s` ahead (the features' future_idx): the model's current agents
// as the ego would see them after driving on at its current velocity ("held_agent_future_<figure>",
// at the current agents' threshold), and the true current agents seen from the ego's true pose
// then ("held_truth_agent_future_<figure>"): what knowing every agent now, but not its motion, can score.
std::map<std::string, double> evaluate_world(world_model::SGDriveImpl& model, const std::vector<WorldSample>& samples,
                                             const world_model::BatchFormat& format, const WorldPrediction& prior,
                                             int batch_size, const DetectionThresholds& thresholds = {},
                                             double horizon_s = 1);

}  // namespace sgdrive
