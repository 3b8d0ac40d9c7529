// Figures of SGDrive's world heads against their targets on a split (docs/reference/sgdrive.md §6):
// occupancy IoU at t and t+n, safety-critical agent detection, goal error; and the trivial
// baselines (all-free occupancy, no detections, mean goal) expressed as predictions for the same code.
//
// Convention: every ratio whose denominator is zero is NaN ("undefined", null in JSON), never 0.
// So the all-free occupancy baseline has IoU 0 and recall 0 but precision NaN, and "no
// detections" has recall 0, F1 0, AP 0 but precision, centre error and class accuracy NaN.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/config.h"
#include "features/agent_targets.h"
#include "features/occupancy_target.h"
#include "features/sample.h"
#include "geometry/se2.h"

namespace sgdrive {

constexpr int kAgentClasses = kAgentNoObject + 1;  // vehicle, pedestrian, bicycle, no object (§6.2)

// The inverse of agent_label for the detected labels 0, 1, 2.
AgentClass agent_class_of_label(int label);

struct WorldEvalConfig {
  double gate_m = 2;  // a detection matches a GT box only when their centres are this close
  // AP distance thresholds (centre distance, as nuScenes' detection AP): the mean over them is mAP.
  std::vector<double> ap_thresholds_m = {0.5, 1, 2, 4};
};
void read_config(ConfigReader& reader, WorldEvalConfig& config);

// The occupancy decoder's output made binary: occupied where the probability of "occupied" is at
// least `threshold`. `probability` is flat [x][y][z] as OccupancyGrid; a wrong size or a
// non-finite value is an Error.
OccupancyGrid threshold_occupancy(const std::vector<float>& probability, int nx, int ny, int nz,
                                  double threshold = 0.5);

// Voxel counts summed over a data set, so IoU is the dataset-level TP / (TP + FP + FN).
struct OccupancyScore {
  int64_t true_positive = 0, false_positive = 0, false_negative = 0;
  int samples = 0;
  // Grids of different shape are an Error.
  void add(const OccupancyGrid& predicted, const OccupancyGrid& target);
  double iou() const;
  double precision() const;
  double recall() const;
};

// One query of the agent head: its box as AgentTarget::box and its class probabilities (softmax
// of the 4 logits, no-object last).
struct AgentPrediction {
  std::array<float, 7> box{};  // x, y, z, length, width, height, yaw
  std::array<float, kAgentClasses> probability{};
};

// The most likely of the three real classes, and its probability (the detection's confidence).
int predicted_class(const AgentPrediction& p);
float confidence(const AgentPrediction& p);
// A query is a detection when its confidence is at least `threshold`; without one (uncalibrated),
// when its most likely class of all four is not "no object".
bool is_detection(const AgentPrediction& p, std::optional<double> threshold = std::nullopt);
// The detections as boxes with their predicted class (for figures).
std::vector<AgentTarget> detections(const std::vector<AgentPrediction>& predictions,
                                    std::optional<double> threshold = std::nullopt);

// The t+n references of the future-agent head (held_still): `agents` (one frame's) as the ego
// would see them after `ego_motion`, its pose then in the current ego frame, if they stood still:
// centres and yaws moved into that frame, classes and confidences kept.
std::vector<AgentPrediction> held_still(std::vector<AgentPrediction> agents, const SE2& ego_motion);
// Ground-truth boxes as predictions certain of their class.
std::vector<AgentPrediction> certain_predictions(const std::vector<AgentTarget>& targets);

// Detection figures over a data set. At the operating point (detections = is_detection), each
// sample's detections and GT boxes are matched one-to-one, class-agnostically, by Hungarian
// assignment on centre distance among pairs within gate_m (the most pairs, then the least total
// distance). AP is class-wise and all-point (area under the monotone precision envelope, as
// VOC 2010+ / COCO): every query ranked over the whole data set by the probability of its most
// likely real class, greedily matched in that order to the nearest unmatched GT box of its class
// within the threshold (nuScenes' centre-distance rule); mAP = mean over thresholds and over the
// classes that have GT boxes.
class AgentScore {
 public:
  explicit AgentScore(WorldEvalConfig config = {}, std::optional<double> detection_threshold = std::nullopt);
  void add(const std::vector<AgentPrediction>& predictions, const std::vector<AgentTarget>& targets);

  int samples() const { return static_cast<int>(targets_.size()); }
  int64_t targets() const { return target_count_; }
  int64_t detected() const { return detection_count_; }
  int64_t matched() const { return matched_; }
  std::optional<double> detection_threshold() const { return detection_threshold_; }
  double precision() const;
  double recall() const;
  double f1() const;
  double centre_error_m() const;  // mean over matched pairs
  double class_accuracy() const;  // matched pairs whose predicted class is the GT class
  double average_precision(int label, double threshold_m) const;
  double mean_average_precision() const;

 private:
  struct Ranked {
    float confidence;
    int sample, label;
    Vec2 centre;
  };
  WorldEvalConfig config_;
  std::optional<double> detection_threshold_;
  int64_t target_count_ = 0, detection_count_ = 0, matched_ = 0, correct_class_ = 0;
  double centre_error_sum_ = 0;
  std::vector<Ranked> ranked_;                     // every query of every sample
  std::vector<std::vector<AgentTarget>> targets_;  // per sample, for AP
};

// Goal error in metres: L1 = |dx| + |dy| (twice the §6.3 training loss, a mean over x and y) and
// L2 = the Euclidean distance, each averaged over samples.
struct GoalScore {
  double l1_sum = 0, l2_sum = 0;
  int samples = 0;
  void add(Vec2 predicted, Vec2 target);
  double l1_m() const;
  double l2_m() const;
};

// What the world heads predict for one sample; a group whose target is off (an empty grid, the
// future groups without dream queries) is not scored.
struct WorldPrediction {
  OccupancyGrid occupancy, occupancy_future;  // binary, e.g. threshold_occupancy
  std::vector<AgentPrediction> agents, agents_future;
  Vec2 goal;
};

// One agent group's figures under "<group>_<figure>", as WorldEvaluator::figures names them
// (nothing when no sample was scored).
std::map<std::string, double> agent_figures(const std::string& group, const AgentScore& score,
                                            const WorldEvalConfig& config = {});

// The trivial baselines as a prediction: all-free occupancy of the target's shape, no
// detections, and `goal` (mean_goal of the train split).
WorldPrediction trivial_prediction(const WorldSample& target, Vec2 goal);
// The mean of the goals (an empty list is an Error).
Vec2 mean_goal(const std::vector<Vec2>& goals);

// The samples' non-empty grids of one group (&WorldSample::occupancy or ::occupancy_future).
std::vector<const OccupancyGrid*> occupancy_grids(const std::vector<WorldSample>& samples,
                                                  OccupancyGrid WorldSample::*group);
// Per voxel (in OccupancyGrid::index order), the number of `grids` that mark it occupied. Grids of
// different shape, or none, are an Error.
std::vector<int> occupied_counts(const std::vector<const OccupancyGrid*>& grids);
// Per voxel, occupied when at least half of the grids are.
OccupancyGrid majority_occupancy(const std::vector<const OccupancyGrid*>& grids);
// The train split's prior as a prediction: the majority occupancy of each group (the LiDAR's
// ground rings and the corridor's usual extent are the same in most scenes, so all-free is a weak
// reference for occupancy), no detections, and `goal`.
WorldPrediction prior_prediction(const std::vector<WorldSample>& train, Vec2 goal);

// The operating point of each agent group (is_detection): none, or calibrated on the train split.
struct DetectionThresholds {
  std::optional<double> agent, agent_future;
};
// The confidence threshold (a multiple of 0.05 in [0.05, 0.95]) at which the detections of
// `predictions` score the best F1 against `targets` (one list per sample; the higher threshold on
// a tie, so 0.95 when nothing is ever matched). A detector's operating point chosen on training
// data: with ~1 target among 16 queries the class head's no-object margin is small and varies from
// run to run, and the uncalibrated rule then detects all or nothing at the same ranking (mAP).
double calibrated_detection_threshold(const std::vector<std::vector<AgentPrediction>>& predictions,
                                      const std::vector<std::vector<AgentTarget>>& targets,
                                      const WorldEvalConfig& config = {});
// Both groups' thresholds from predictions of the samples (a group a prediction does not hold,
// e.g. the future agents without dream queries, stays uncalibrated). Sizes must agree.
DetectionThresholds calibrate_detection_thresholds(const std::vector<WorldPrediction>& predictions,
                                                   const std::vector<WorldSample>& samples,
                                                   const WorldEvalConfig& config = {});

// All groups over a data set. figures() names each figure "<group>_<figure>": groups occ,
// occ_future, agent, agent_future, goal; e.g. occ_iou, occ_future_precision, agent_recall,
// agent_centre_error_m, agent_map, agent_ap_vehicle (mean over thresholds), goal_l1_m, plus the
// counts samples, agent_targets, agent_detections, and agent_threshold when calibrated. Groups never
// scored are left out.
class WorldEvaluator {
 public:
  explicit WorldEvaluator(WorldEvalConfig config = {}, DetectionThresholds thresholds = {});
  void add(const WorldPrediction& prediction, const WorldSample& target);
  std::map<std::string, double> figures() const;

 private:
  int samples_ = 0;
  OccupancyScore occupancy_, occupancy_future_;
  AgentScore agents_, agents_future_;
  GoalScore goal_;
  WorldEvalConfig config_;
};

}  // namespace sgdrive
