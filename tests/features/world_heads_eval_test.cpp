#include "features/world_heads_eval.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/error.h"

namespace sgdrive {
namespace {

// A 2 × 2 × 2 grid with the given flat indices occupied.
OccupancyGrid grid_with(std::vector<int> occupied) {
  OccupancyGrid g{2, 2, 2, std::vector<uint8_t>(8, 0)};
  for (int i : occupied) g.cells[i] = 1;
  return g;
}

AgentTarget target(int label, double x, double y) { return {label, {float(x), float(y), 0, 4, 2, 1.5, 0}, ""}; }

AgentPrediction prediction(double x, double y, std::array<float, 4> probability) {
  return {{float(x), float(y), 0, 4, 2, 1.5, 0}, probability};
}

TEST(OccupancyScore, CountsVoxelsAndSumsThemOverTheDataSet) {
  OccupancyScore s;
  s.add(grid_with({1, 2, 3, 4}), grid_with({0, 1, 2}));  // TP {1, 2}, FP {3, 4}, FN {0}
  EXPECT_EQ(s.true_positive, 2);
  EXPECT_EQ(s.false_positive, 2);
  EXPECT_EQ(s.false_negative, 1);
  EXPECT_DOUBLE_EQ(s.iou(), 2.0 / 5);
  EXPECT_DOUBLE_EQ(s.precision(), 0.5);
  EXPECT_DOUBLE_EQ(s.recall(), 2.0 / 3);
  s.add(grid_with({7}), grid_with({7}));
  // Dataset level: 3 / (3 + 2 + 1), not the mean of the per-sample IoUs (0.4 and 1).
  EXPECT_DOUBLE_EQ(s.iou(), 0.5);
  EXPECT_EQ(s.samples, 2);
}

TEST(OccupancyScore, AllFreePredictionHasUndefinedPrecision) {
  OccupancyScore s;
  s.add(grid_with({}), grid_with({0, 5}));
  EXPECT_EQ(s.iou(), 0);
  EXPECT_EQ(s.recall(), 0);
  EXPECT_TRUE(std::isnan(s.precision()));
  OccupancyScore empty;
  empty.add(grid_with({}), grid_with({}));
  EXPECT_TRUE(std::isnan(empty.iou()));
}

TEST(OccupancyScore, GridsOfDifferentShapeAreAnError) {
  OccupancyScore s;
  OccupancyGrid other{2, 4, 1, std::vector<uint8_t>(8, 0)};
  EXPECT_THROW(s.add(other, grid_with({})), Error);
}

TEST(ThresholdOccupancy, OccupiedFromTheThresholdOn) {
  OccupancyGrid g = threshold_occupancy({0.2f, 0.5f, 0.7f, 0.49f}, 1, 2, 2);
  EXPECT_EQ(g.nx, 1);
  EXPECT_EQ(g.ny, 2);
  EXPECT_EQ(g.nz, 2);
  EXPECT_EQ(g.cells, (std::vector<uint8_t>{0, 1, 1, 0}));
  EXPECT_EQ(threshold_occupancy({0.2f, 0.5f, 0.7f, 0.49f}, 1, 2, 2, 0.6).cells, (std::vector<uint8_t>{0, 0, 1, 0}));
  EXPECT_THROW(threshold_occupancy({0.2f, 0.5f, 0.7f}, 1, 2, 2), Error);
  EXPECT_THROW(threshold_occupancy({0.2f, std::numeric_limits<float>::quiet_NaN()}, 1, 1, 2), Error);
}

TEST(AgentPrediction, DetectionAtAThreshold) {
  const AgentPrediction p = prediction(0, 0, {0.2f, 0.3f, 0.1f, 0.4f});
  EXPECT_FLOAT_EQ(confidence(p), 0.3f);
  EXPECT_FALSE(is_detection(p));  // uncalibrated: no object is the most likely class
  EXPECT_TRUE(is_detection(p, 0.3));
  EXPECT_FALSE(is_detection(p, 0.35));
  EXPECT_EQ(detections({p, prediction(1, 1, {0.9f, 0, 0, 0.1f})}, 0.35).size(), 1u);
}

TEST(AgentPrediction, HeldStillIsSeenFromTheEgosLaterPose) {
  // The ego ends 5 m ahead, 1 m left, turned 90° left: a still agent 10 m ahead and 2 m left is
  // then 1 m ahead of it and 5 m to its right, its yaw 0.1 − π/2; class and confidence are kept.
  AgentPrediction p = prediction(10, 2, {0.1f, 0.6f, 0.1f, 0.2f});
  p.box[6] = 0.1f;
  const std::vector<AgentPrediction> held = held_still({p}, SE2(5, 1, M_PI / 2));
  ASSERT_EQ(held.size(), 1u);
  EXPECT_NEAR(held[0].box[0], 1, 1e-5);
  EXPECT_NEAR(held[0].box[1], -5, 1e-5);
  EXPECT_NEAR(held[0].box[6], 0.1 - M_PI / 2, 1e-5);
  EXPECT_EQ(held[0].probability, p.probability);
  // Ground truth as predictions: its box, and its class certain.
  AgentTarget t{2, {3, 4, 0, 1, 1, 1, 0}, "track"};
  const std::vector<AgentPrediction> certain = certain_predictions({t});
  ASSERT_EQ(certain.size(), 1u);
  EXPECT_EQ(certain[0].box, t.box);
  EXPECT_EQ(certain[0].probability, (std::array<float, kAgentClasses>{0, 0, 1, 0}));
  // A perfect detector held still where nothing moved scores every figure at its best.
  AgentScore score;
  score.add(held_still(certain, SE2()), {t});
  const std::map<std::string, double> figures = agent_figures("g", score);
  EXPECT_EQ(figures.at("g_recall"), 1);
  EXPECT_EQ(figures.at("g_map"), 1);
  EXPECT_EQ(figures.at("g_ap_bicycle"), 1);
  EXPECT_TRUE(agent_figures("g", AgentScore()).empty());
}

TEST(DetectionThreshold, CalibratedAtTheBestF1OnTheGivenSamples) {
  // Two samples with one agent each. Detected, by threshold: > 0.8 none (F1 0); 0.65–0.8 the first
  // sample's hit (1 of 1 right, 1 of 2 found: F1 2·1 / (1 + 2) = 0.667); 0.45–0.6 also its miss
  // (2 / 4 = 0.5); 0.35–0.4 the second's hit too (4 / 5 = 0.8); ≤ 0.3 its miss too (4 / 6).
  const std::vector<std::vector<AgentPrediction>> predictions = {
      {prediction(10, 0, {0.8f, 0.1f, 0.05f, 0.05f}), prediction(20, 5, {0.6f, 0.2f, 0.1f, 0.1f})},
      {prediction(5, 5, {0.1f, 0.4f, 0.1f, 0.4f}), prediction(30, 0, {0.3f, 0.1f, 0.1f, 0.5f})}};
  const std::vector<std::vector<AgentTarget>> targets = {{target(0, 10, 0)}, {target(1, 5, 5)}};
  EXPECT_NEAR(calibrated_detection_threshold(predictions, targets), 0.40, 1e-9);  // the higher of 0.35, 0.40
  // Nothing ever within the gate: every threshold scores 0, and the highest is kept.
  EXPECT_NEAR(calibrated_detection_threshold(predictions, {{target(0, 40, 0)}, {}}), 0.95, 1e-9);
  EXPECT_THROW(calibrated_detection_threshold(predictions, {{}}), Error);

  // Per group over world samples; a group the predictions do not hold stays uncalibrated.
  std::vector<WorldSample> samples(2);
  std::vector<WorldPrediction> world(2);
  for (size_t i = 0; i < 2; ++i) samples[i].agents = targets[i], world[i].agents = predictions[i];
  const DetectionThresholds t = calibrate_detection_thresholds(world, samples);
  ASSERT_TRUE(t.agent.has_value());
  EXPECT_NEAR(*t.agent, 0.40, 1e-9);
  EXPECT_FALSE(t.agent_future.has_value());
  // The evaluator detects at the calibrated threshold and reports it.
  WorldEvaluator eval({}, t);
  for (size_t i = 0; i < 2; ++i) eval.add(world[i], samples[i]);
  const auto figures = eval.figures();
  EXPECT_EQ(figures.at("agent_detections"), 3);
  EXPECT_NEAR(figures.at("agent_f1"), 0.8, 1e-12);
  EXPECT_NEAR(figures.at("agent_threshold"), 0.40, 1e-9);
}

TEST(AgentPrediction, ClassAndDetection) {
  AgentPrediction p = prediction(0, 0, {0.2f, 0.3f, 0.1f, 0.4f});
  EXPECT_EQ(predicted_class(p), 1);  // the best real class even when no-object wins
  EXPECT_FALSE(is_detection(p));
  p.probability = {0.5f, 0.3f, 0.1f, 0.1f};
  EXPECT_TRUE(is_detection(p));
  std::vector<AgentTarget> d = detections({prediction(1, 2, {0.1f, 0.1f, 0.7f, 0.1f}), prediction(3, 4, {0, 0, 0, 1})});
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].label, 2);
  EXPECT_EQ(d[0].box[0], 1);
  EXPECT_EQ(d[0].box[1], 2);
}

TEST(AgentPrediction, LabelsAreTheFirstThreeClasses) {
  EXPECT_EQ(agent_class_of_label(0), AgentClass::vehicle);
  EXPECT_EQ(agent_class_of_label(1), AgentClass::pedestrian);
  EXPECT_EQ(agent_class_of_label(2), AgentClass::bicycle);
  for (int label = 0; label < kAgentNoObject; ++label) EXPECT_EQ(agent_label(agent_class_of_label(label)), label);
  EXPECT_THROW(agent_class_of_label(kAgentNoObject), Error);
}

TEST(AgentScore, OperatingPointFigures) {
  AgentScore s;                                            // gate 2 m
  s.add({prediction(10.6, 0.8, {0.7f, 0.1f, 0.1f, 0.1f}),  // 1.0 m from the vehicle, right class
         prediction(5, 4.5, {0.5f, 0.3f, 0.1f, 0.1f}),     // 1.5 m from the pedestrian, called a vehicle
         prediction(30, 0, {0.3f, 0.05f, 0.05f, 0.6f}),    // no object: not a detection
         prediction(20, -1, {0.1f, 0.05f, 0.8f, 0.05f})},  // 4 m from the bicycle: beyond the gate
        {target(0, 10, 0), target(1, 5, 3), target(2, 20, -5)});
  EXPECT_EQ(s.detected(), 3);
  EXPECT_EQ(s.targets(), 3);
  EXPECT_EQ(s.matched(), 2);
  EXPECT_NEAR(s.precision(), 2.0 / 3, 1e-12);
  EXPECT_NEAR(s.recall(), 2.0 / 3, 1e-12);
  EXPECT_NEAR(s.f1(), 2.0 / 3, 1e-12);
  EXPECT_NEAR(s.centre_error_m(), 1.25, 1e-6);
  EXPECT_DOUBLE_EQ(s.class_accuracy(), 0.5);
}

TEST(AgentScore, MatchingMaximisesPairsWithinTheGate) {
  // The least total distance pairs d2–g1 (0.1 m) and d1–g2 (2.05 m, beyond the gate): one match.
  // Within the gate both pair up, d1–g1 (√2) and d2–g2 (√1.9025).
  AgentScore s;
  std::array<float, 4> vehicle{1, 0, 0, 0};
  s.add({prediction(0, 0, vehicle), prediction(1, 1.1, vehicle)}, {target(0, 1, 1), target(0, 0, 2.05)});
  EXPECT_EQ(s.matched(), 2);
  EXPECT_DOUBLE_EQ(s.recall(), 1);
  EXPECT_NEAR(s.centre_error_m(), (std::sqrt(2.0) + std::sqrt(1.9025)) / 2, 1e-6);
}

TEST(AgentScore, AllPointAveragePrecisionOverTheDataSet) {
  WorldEvalConfig config;
  config.ap_thresholds_m = {0.25, 2};
  AgentScore s(config);
  auto vehicle = [](float p) { return std::array<float, 4>{p, 0, 0, 1 - p}; };
  s.add({prediction(10.3, 0, vehicle(0.9f)), prediction(25, 0, vehicle(0.8f)), prediction(20, 0.4, vehicle(0.6f))},
        {target(0, 10, 0), target(0, 20, 0)});
  s.add({prediction(5, 5.2, vehicle(0.7f)), prediction(0, 0, vehicle(0.1f))}, {target(0, 5, 5)});
  // Ranked 0.9 (0.3 m off), 0.8 (5 m), 0.7 (0.2 m), 0.6 (0.4 m), 0.1 (7 m); 3 GT boxes.
  // 2 m: TP FP TP TP FP, precision 1 ½ ⅔ ¾ ⅗, envelope 1 ¾ ¾ ¾ ⅗: AP = ⅓·1 + ⅓·¾ + ⅓·¾ = ⅚.
  EXPECT_NEAR(s.average_precision(0, 2), 5.0 / 6, 1e-12);
  // 0.25 m: only the 0.7 one, at rank 3: AP = ⅓ · ⅓.
  EXPECT_NEAR(s.average_precision(0, 0.25), 1.0 / 9, 1e-12);
  EXPECT_TRUE(std::isnan(s.average_precision(1, 2)));  // no pedestrian in the data
  EXPECT_NEAR(s.mean_average_precision(), (5.0 / 6 + 1.0 / 9) / 2, 1e-12);
}

TEST(AgentScore, NoDetectionsBaseline) {
  AgentScore s;
  s.add({}, {target(0, 10, 0)});
  EXPECT_EQ(s.recall(), 0);
  EXPECT_EQ(s.f1(), 0);
  EXPECT_EQ(s.average_precision(0, 2), 0);
  EXPECT_EQ(s.mean_average_precision(), 0);
  EXPECT_TRUE(std::isnan(s.precision()));
  EXPECT_TRUE(std::isnan(s.centre_error_m()));
  EXPECT_TRUE(std::isnan(s.class_accuracy()));
}

TEST(AgentScore, BadInputIsAnError) {
  AgentScore s;
  EXPECT_THROW(s.add({prediction(std::nan(""), 0, {1, 0, 0, 0})}, {}), Error);
  EXPECT_THROW(s.add({}, {target(3, 0, 0)}), Error);
}

TEST(GoalScore, MeanL1AndL2InMetres) {
  GoalScore s;
  s.add({3, 4}, {0, 0});   // L1 7, L2 5
  s.add({1, 1}, {2, -1});  // (-1, 2): L1 3, L2 √5
  EXPECT_DOUBLE_EQ(s.l1_m(), 5);
  EXPECT_DOUBLE_EQ(s.l2_m(), (5 + std::sqrt(5.0)) / 2);
  EXPECT_THROW(s.add({std::nan(""), 0}, {0, 0}), Error);
  Vec2 mean = mean_goal({{0, 0}, {2, 4}, {4, -1}});
  EXPECT_DOUBLE_EQ(mean.x, 2);
  EXPECT_DOUBLE_EQ(mean.y, 1);
  EXPECT_THROW(mean_goal({}), Error);
}

TEST(PriorPrediction, MajorityVoxelsTheMeanGoalAndNoDetections) {
  // Voxel 0 in 3 of 3 grids, 3 in 2 of 3, 5 in 1 of 3: the majority keeps 0 and 3.
  const OccupancyGrid a = grid_with({0, 3, 5}), b = grid_with({0, 3}), c = grid_with({0});
  EXPECT_EQ(occupied_counts({&a, &b, &c}), (std::vector<int>{3, 0, 0, 2, 0, 1, 0, 0}));  // 2×2×2 grids
  EXPECT_EQ(majority_occupancy({&a, &b, &c}).cells, grid_with({0, 3}).cells);
  EXPECT_EQ(majority_occupancy({&a, &c}).cells, grid_with({0, 3, 5}).cells);  // 1 of 2 is half: kept
  const OccupancyGrid wrong{1, 2, 2, std::vector<uint8_t>(4, 0)};
  EXPECT_THROW(majority_occupancy({&a, &wrong}), Error);
  EXPECT_THROW(majority_occupancy({}), Error);

  std::vector<WorldSample> train(3);
  train[0].occupancy = a, train[1].occupancy = b, train[2].occupancy = c;
  train[0].agents = {target(0, 10, 0)};
  const WorldPrediction p = prior_prediction(train, {7, 1});
  EXPECT_EQ(p.occupancy.cells, grid_with({0, 3}).cells);
  EXPECT_TRUE(p.occupancy_future.cells.empty());  // no future grids in the train samples
  EXPECT_TRUE(p.agents.empty());
  EXPECT_EQ(p.goal.x, 7);
  EXPECT_EQ(p.goal.y, 1);
}

TEST(WorldEvaluator, TrivialBaselineFiguresAndOnlyTheGroupsScored) {
  WorldSample sample;
  sample.occupancy = grid_with({0, 3});
  sample.agents = {target(1, 8, 1)};
  sample.goal = {12, 1};
  WorldEvaluator eval;
  eval.add(trivial_prediction(sample, {10, 0}), sample);
  auto f = eval.figures();
  EXPECT_EQ(f.at("samples"), 1);
  EXPECT_EQ(f.at("occ_iou"), 0);
  EXPECT_EQ(f.at("occ_recall"), 0);
  EXPECT_TRUE(std::isnan(f.at("occ_precision")));
  EXPECT_EQ(f.at("agent_targets"), 1);
  EXPECT_EQ(f.at("agent_detections"), 0);
  EXPECT_EQ(f.at("agent_recall"), 0);
  EXPECT_EQ(f.at("agent_map"), 0);
  EXPECT_EQ(f.at("agent_ap_pedestrian"), 0);
  EXPECT_TRUE(std::isnan(f.at("agent_ap_vehicle")));
  EXPECT_DOUBLE_EQ(f.at("goal_l1_m"), 3);
  EXPECT_DOUBLE_EQ(f.at("goal_l2_m"), std::sqrt(5.0));
  EXPECT_EQ(f.count("occ_future_iou"), 0u);  // no future grid, no future agents: off
  EXPECT_EQ(f.count("agent_future_recall"), 0u);
}

TEST(WorldEvaluator, PerfectPredictionScoresOne) {
  WorldSample sample;
  sample.occupancy = grid_with({0, 3});
  sample.occupancy_future = grid_with({6});
  sample.agents_future = {target(2, 4, -2)};
  sample.goal = {12, 1};
  WorldPrediction p{sample.occupancy, sample.occupancy_future, {}, {prediction(4, -2, {0, 0, 0.9f, 0.1f})}, {12, 1}};
  WorldEvaluator eval;
  eval.add(p, sample);
  auto f = eval.figures();
  EXPECT_EQ(f.at("occ_iou"), 1);
  EXPECT_EQ(f.at("occ_future_iou"), 1);
  EXPECT_EQ(f.at("agent_future_f1"), 1);
  EXPECT_EQ(f.at("agent_future_class_accuracy"), 1);
  EXPECT_EQ(f.at("agent_future_centre_error_m"), 0);
  EXPECT_EQ(f.at("agent_future_map"), 1);
  EXPECT_EQ(f.at("goal_l1_m"), 0);
  EXPECT_EQ(f.count("agent_recall"), 0u);  // nothing predicted nor present at t
}

TEST(WorldEvalConfig, ReadsAndRejects) {
  WorldEvalConfig config;
  ConfigReader ok(nlohmann::json{{"gate_m", 3.0}, {"ap_thresholds_m", {1.0, 2.0}}}, "eval.json");
  read_config(ok, config);
  EXPECT_EQ(config.gate_m, 3);
  EXPECT_EQ(config.ap_thresholds_m, (std::vector<double>{1, 2}));
  ConfigReader unknown(nlohmann::json{{"gate", 3.0}}, "eval.json");
  EXPECT_THROW(read_config(unknown, config), Error);
  ConfigReader negative(nlohmann::json{{"ap_thresholds_m", {-1.0}}}, "eval.json");
  EXPECT_THROW(read_config(negative, config), Error);
}

}  // namespace
}  // namespace sgdrive
