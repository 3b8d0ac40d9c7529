#include "train/stage1_evaluation.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace sgdrive {
namespace {

// logits [2, X, Y, Z] → the binary grid of p(occupied) ≥ threshold.
OccupancyGrid occupancy_of(const torch::Tensor& logits, double threshold) {
  const torch::Tensor p = torch::softmax(logits.to(torch::kFloat32), 0)[1].contiguous();
  const std::vector<float> values(p.data_ptr<float>(), p.data_ptr<float>() + p.numel());
  return threshold_occupancy(values, int(p.size(0)), int(p.size(1)), int(p.size(2)), threshold);
}

// logits [Q, 4], boxes [Q, 7] → one prediction per agent query.
std::vector<AgentPrediction> agents_of(const torch::Tensor& logits, const torch::Tensor& boxes) {
  const torch::Tensor p = torch::softmax(logits.to(torch::kFloat32), 1).contiguous();
  const torch::Tensor b = boxes.to(torch::kFloat32).contiguous();
  std::vector<AgentPrediction> out(size_t(p.size(0)));
  for (size_t q = 0; q < out.size(); ++q) {
    std::copy_n(b[int64_t(q)].data_ptr<float>(), 7, out[q].box.begin());
    std::copy_n(p[int64_t(q)].data_ptr<float>(), kAgentClasses, out[q].probability.begin());
  }
  return out;
}

// The GT ego pose `horizon_s` ahead, one of the trajectory's poses.
SE2 future_pose(const Trajectory& future, double horizon_s) {
  const double steps = horizon_s / future.interval_s;
  const long k = std::lround(steps);
  require(std::abs(steps - double(k)) < 1e-6 && k >= 1 && k <= long(future.poses.size()),
          "world evaluation: no GT pose {} s ahead in a trajectory of {} poses at {} s", horizon_s,
          future.poses.size(), future.interval_s);
  return future.poses[size_t(k - 1)];
}

// `figures` into `out`, each name with `prefix` before it.
void add_prefixed(std::map<std::string, double>& out, const std::string& prefix,
                  const std::map<std::string, double>& figures) {
  for (const auto& [name, value] : figures) out[prefix + name] = value;
}

}  // namespace

std::vector<WorldPrediction> world_predictions(world_model::SGDriveImpl& model, const world_model::WorldBatch& batch,
                                               const world_model::SGDriveOutput& output) {
  const world_model::WorldPredictions p = model.heads->forward(output.states);
  // Not ½: at ½ the class-weighted decoder marks nearly every voxel a LiDAR ring ever crossed (IoU
  // 0.22 against 0.44 at 0.99 on the tiny demo's test split).
  const double threshold = world_model::occupied_threshold(model.config().occupancy_loss);
  std::vector<WorldPrediction> out(size_t(batch.size()));
  for (int64_t b = 0; b < batch.size(); ++b) {
    WorldPrediction& w = out[size_t(b)];
    if (p.occ.defined()) w.occupancy = occupancy_of(p.occ[b], threshold);
    if (p.occ_future.defined()) w.occupancy_future = occupancy_of(p.occ_future[b], threshold);
    if (p.agent.logits.defined()) w.agents = agents_of(p.agent.logits[b], p.agent.boxes[b]);
    if (p.agent_future.logits.defined()) w.agents_future = agents_of(p.agent_future.logits[b], p.agent_future.boxes[b]);
    if (p.goal.defined()) w.goal = {p.goal[b][0].item<double>(), p.goal[b][1].item<double>()};
  }
  return out;
}

std::vector<WorldPrediction> predict_world(world_model::SGDriveImpl& model, const std::vector<WorldSample>& samples,
                                           const world_model::BatchFormat& format, int batch_size) {
  torch::NoGradGuard no_grad;
  std::vector<WorldPrediction> out;
  for (size_t start = 0; start < samples.size(); start += size_t(batch_size)) {
    const size_t end = std::min(samples.size(), start + size_t(batch_size));
    std::vector<world_model::WorldExample> examples;
    for (size_t i = start; i < end; ++i) examples.push_back(world_model::trajectory_example(samples[i], format));
    std::vector<const world_model::WorldExample*> batch;
    for (const world_model::WorldExample& e : examples) batch.push_back(&e);
    const world_model::WorldBatch b = world_model::make_world_batch(batch, format, false);
    for (WorldPrediction& p : world_predictions(model, b, model.forward(b))) out.push_back(std::move(p));
  }
  return out;
}

std::map<std::string, double> evaluate_world(world_model::SGDriveImpl& model, const std::vector<WorldSample>& samples,
                                             const world_model::BatchFormat& format, const WorldPrediction& prior,
                                             int batch_size, const DetectionThresholds& thresholds,
                                             double horizon_s) {
  const std::vector<WorldPrediction> predictions = predict_world(model, samples, format, batch_size);
  WorldEvaluator evaluator({}, thresholds), baseline, prior_evaluator;
  AgentScore held({}, thresholds.agent), held_truth;
  for (size_t i = 0; i < samples.size(); ++i) {
    evaluator.add(predictions[i], samples[i]);
    baseline.add(trivial_prediction(samples[i], prior.goal), samples[i]);
    prior_evaluator.add(prior, samples[i]);
    if (predictions[i].agents.empty() || predictions[i].agents_future.empty()) continue;
    const WorldSample& s = samples[i];
    const SE2 driven_on(s.ego[kWorldEgoVelocity] * horizon_s, s.ego[kWorldEgoVelocity + 1] * horizon_s, 0);
    held.add(held_still(predictions[i].agents, driven_on), s.agents_future);
    held_truth.add(held_still(certain_predictions(s.agents), future_pose(s.future, horizon_s)), s.agents_future);
  }
  std::map<std::string, double> figures = evaluator.figures();
  add_prefixed(figures, "baseline_", baseline.figures());
  add_prefixed(figures, "prior_", prior_evaluator.figures());
  add_prefixed(figures, "held_", agent_figures("agent_future", held));
  add_prefixed(figures, "held_truth_", agent_figures("agent_future", held_truth));
  return figures;
}

}  // namespace sgdrive
