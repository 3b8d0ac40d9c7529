#include "features/world_heads_eval.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "common/assignment.h"
#include "common/error.h"

namespace sgdrive {
namespace {

constexpr double kUndefined = std::numeric_limits<double>::quiet_NaN();

double ratio(double numerator, double denominator) { return denominator > 0 ? numerator / denominator : kUndefined; }

Vec2 centre(const std::array<float, 7>& box) { return {box[0], box[1]}; }

void check_prediction(const AgentPrediction& p, size_t index) {
  bool finite = std::all_of(p.box.begin(), p.box.end(), [](float v) { return std::isfinite(v); }) &&
                std::all_of(p.probability.begin(), p.probability.end(), [](float v) { return std::isfinite(v); });
  require(finite, "agent prediction {}: a box value or class probability is not finite", index);
}

// Hungarian assignment on centre distance where pairs beyond the gate cost more than any set of
// gated pairs together, so the most gated pairs are matched first; the ungated ones are dropped.
std::vector<std::pair<int, int>> gated_matches(const std::vector<Vec2>& detected, const std::vector<Vec2>& truth,
                                               double gate) {
  const int rows = static_cast<int>(detected.size()), cols = static_cast<int>(truth.size());
  const double ungated = gate * (std::min(rows, cols) + 1) + 1;
  std::vector<double> cost(size_t(rows) * cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      double d = distance(detected[r], truth[c]);
      cost[size_t(r) * cols + c] = d <= gate ? d : ungated;
    }
  std::vector<std::pair<int, int>> kept;
  for (auto [r, c] : linear_sum_assignment(cost, rows, cols))
    if (distance(detected[r], truth[c]) <= gate) kept.emplace_back(r, c);
  return kept;
}

// All-point AP from the TP flags of confidence-ranked detections: the area under the precision
// envelope (at each rank the best precision at that recall or beyond).
double all_point_ap(const std::vector<bool>& is_true_positive, int64_t positives) {
  if (positives == 0) return kUndefined;
  std::vector<double> precision, recall;
  int64_t tp = 0;
  for (size_t k = 0; k < is_true_positive.size(); ++k) {
    tp += is_true_positive[k];
    precision.push_back(double(tp) / double(k + 1));
    recall.push_back(double(tp) / double(positives));
  }
  for (size_t k = precision.size(); k-- > 1;) precision[k - 1] = std::max(precision[k - 1], precision[k]);
  double ap = 0, previous_recall = 0;
  for (size_t k = 0; k < recall.size(); ++k) {
    ap += (recall[k] - previous_recall) * precision[k];
    previous_recall = recall[k];
  }
  return ap;
}

}  // namespace

AgentClass agent_class_of_label(int label) {
  require(label >= 0 && label < kAgentNoObject, "agent label {} is not 0, 1 or 2", label);
  constexpr AgentClass kClasses[kAgentNoObject] = {AgentClass::vehicle, AgentClass::pedestrian, AgentClass::bicycle};
  return kClasses[label];
}

void read_config(ConfigReader& reader, WorldEvalConfig& config) {
  reader.get("gate_m", config.gate_m, 1e-3, 1e3);
  reader.get("ap_thresholds_m", config.ap_thresholds_m);
  require(!config.ap_thresholds_m.empty(), "{}: field 'ap_thresholds_m' is empty", reader.where());
  for (double t : config.ap_thresholds_m)
    require(t > 0 && std::isfinite(t), "{}: field 'ap_thresholds_m' holds {}, thresholds must be positive",
            reader.where(), t);
  reader.finish();
}

OccupancyGrid threshold_occupancy(const std::vector<float>& probability, int nx, int ny, int nz, double threshold) {
  require(nx >= 0 && ny >= 0 && nz >= 0 && probability.size() == size_t(nx) * ny * nz,
          "occupancy probabilities: {} values for a {}x{}x{} grid", probability.size(), nx, ny, nz);
  OccupancyGrid grid{nx, ny, nz, std::vector<uint8_t>(probability.size())};
  for (size_t i = 0; i < probability.size(); ++i) {
    require(std::isfinite(probability[i]), "occupancy probabilities: value {} is not finite", i);
    grid.cells[i] = probability[i] >= threshold;
  }
  return grid;
}

void OccupancyScore::add(const OccupancyGrid& predicted, const OccupancyGrid& target) {
  require(predicted.nx == target.nx && predicted.ny == target.ny && predicted.nz == target.nz &&
              predicted.cells.size() == target.cells.size(),
          "occupancy: predicted grid {}x{}x{} ({} cells), target {}x{}x{} ({} cells)", predicted.nx, predicted.ny,
          predicted.nz, predicted.cells.size(), target.nx, target.ny, target.nz, target.cells.size());
  for (size_t i = 0; i < target.cells.size(); ++i) {
    bool p = predicted.cells[i] != 0, t = target.cells[i] != 0;
    true_positive += p && t;
    false_positive += p && !t;
    false_negative += !p && t;
  }
  ++samples;
}

double OccupancyScore::iou() const {
  return ratio(double(true_positive), double(true_positive + false_positive + false_negative));
}
double OccupancyScore::precision() const {
  return ratio(double(true_positive), double(true_positive + false_positive));
}
double OccupancyScore::recall() const { return ratio(double(true_positive), double(true_positive + false_negative)); }

int predicted_class(const AgentPrediction& p) {
  return static_cast<int>(std::max_element(p.probability.begin(), p.probability.begin() + kAgentNoObject) -
                          p.probability.begin());
}

float confidence(const AgentPrediction& p) { return p.probability[size_t(predicted_class(p))]; }

bool is_detection(const AgentPrediction& p, std::optional<double> threshold) {
  if (threshold) return confidence(p) >= *threshold;
  return std::max_element(p.probability.begin(), p.probability.end()) - p.probability.begin() != kAgentNoObject;
}

std::vector<AgentTarget> detections(const std::vector<AgentPrediction>& predictions, std::optional<double> threshold) {
  std::vector<AgentTarget> out;
  for (const AgentPrediction& p : predictions)
    if (is_detection(p, threshold)) out.push_back({predicted_class(p), p.box, ""});
  return out;
}

std::vector<AgentPrediction> held_still(std::vector<AgentPrediction> agents, const SE2& ego_motion) {
  for (AgentPrediction& p : agents) {
    const Vec2 centre = ego_motion.to_local(Vec2{p.box[0], p.box[1]});
    p.box[0] = float(centre.x), p.box[1] = float(centre.y);
    p.box[6] = float(wrap_angle(p.box[6] - ego_motion.heading));
  }
  return agents;
}

std::vector<AgentPrediction> certain_predictions(const std::vector<AgentTarget>& targets) {
  std::vector<AgentPrediction> out(targets.size());
  for (size_t i = 0; i < targets.size(); ++i) {
    out[i].box = targets[i].box;
    out[i].probability[size_t(targets[i].label)] = 1;
  }
  return out;
}

AgentScore::AgentScore(WorldEvalConfig config, std::optional<double> detection_threshold)
    : config_(std::move(config)), detection_threshold_(detection_threshold) {}

void AgentScore::add(const std::vector<AgentPrediction>& predictions, const std::vector<AgentTarget>& targets) {
  for (size_t i = 0; i < predictions.size(); ++i) check_prediction(predictions[i], i);
  std::vector<Vec2> truth;
  for (const AgentTarget& t : targets) {
    require(t.label >= 0 && t.label < kAgentNoObject, "agent target '{}': label {} is not 0, 1 or 2", t.track_token,
            t.label);
    truth.push_back(centre(t.box));
  }
  const int sample = samples();
  std::vector<Vec2> detected;
  std::vector<int> detected_class;
  for (const AgentPrediction& p : predictions) {
    ranked_.push_back({confidence(p), sample, predicted_class(p), centre(p.box)});
    if (!is_detection(p, detection_threshold_)) continue;
    detected.push_back(centre(p.box));
    detected_class.push_back(predicted_class(p));
  }
  for (auto [d, t] : gated_matches(detected, truth, config_.gate_m)) {
    ++matched_;
    centre_error_sum_ += distance(detected[d], truth[t]);
    correct_class_ += detected_class[d] == targets[t].label;
  }
  target_count_ += static_cast<int64_t>(targets.size());
  detection_count_ += static_cast<int64_t>(detected.size());
  targets_.push_back(targets);
}

double AgentScore::precision() const { return ratio(double(matched_), double(detection_count_)); }
double AgentScore::recall() const { return ratio(double(matched_), double(target_count_)); }
// 2PR / (P + R) = 2 TP / (detections + targets): 0 rather than undefined when nothing is detected.
double AgentScore::f1() const { return ratio(2.0 * matched_, double(detection_count_ + target_count_)); }
double AgentScore::centre_error_m() const { return ratio(centre_error_sum_, double(matched_)); }
double AgentScore::class_accuracy() const { return ratio(double(correct_class_), double(matched_)); }

double AgentScore::average_precision(int label, double threshold_m) const {
  std::vector<const Ranked*> order;
  for (const Ranked& r : ranked_)
    if (r.label == label) order.push_back(&r);
  std::stable_sort(order.begin(), order.end(),
                   [](const Ranked* a, const Ranked* b) { return a->confidence > b->confidence; });
  std::vector<std::vector<bool>> taken(targets_.size());
  int64_t positives = 0;
  for (size_t s = 0; s < targets_.size(); ++s) {
    taken[s].assign(targets_[s].size(), false);
    for (const AgentTarget& t : targets_[s]) positives += t.label == label;
  }
  std::vector<bool> is_true_positive;
  for (const Ranked* r : order) {
    int best = -1;
    double best_distance = threshold_m;
    for (size_t t = 0; t < targets_[r->sample].size(); ++t) {
      const AgentTarget& target = targets_[r->sample][t];
      double d = distance(r->centre, centre(target.box));
      if (target.label == label && !taken[r->sample][t] && d <= best_distance) best = int(t), best_distance = d;
    }
    if (best >= 0) taken[r->sample][best] = true;
    is_true_positive.push_back(best >= 0);
  }
  return all_point_ap(is_true_positive, positives);
}

double AgentScore::mean_average_precision() const {
  double sum = 0;
  int count = 0;
  for (int label = 0; label < kAgentNoObject; ++label)
    for (double threshold : config_.ap_thresholds_m) {
      double ap = average_precision(label, threshold);
      if (std::isnan(ap)) continue;  // no GT box of this class
      sum += ap;
      ++count;
    }
  return ratio(sum, count);
}

void GoalScore::add(Vec2 predicted, Vec2 target) {
  require(std::isfinite(predicted.x) && std::isfinite(predicted.y), "goal prediction ({}, {}) is not finite",
          predicted.x, predicted.y);
  Vec2 d = predicted - target;
  l1_sum += std::abs(d.x) + std::abs(d.y);
  l2_sum += d.norm();
  ++samples;
}

double GoalScore::l1_m() const { return ratio(l1_sum, samples); }
double GoalScore::l2_m() const { return ratio(l2_sum, samples); }

WorldPrediction trivial_prediction(const WorldSample& target, Vec2 goal) {
  auto all_free = [](const OccupancyGrid& g) {
    return OccupancyGrid{g.nx, g.ny, g.nz, std::vector<uint8_t>(g.cells.size(), 0)};
  };
  return {all_free(target.occupancy), all_free(target.occupancy_future), {}, {}, goal};
}

Vec2 mean_goal(const std::vector<Vec2>& goals) {
  require(!goals.empty(), "mean goal: no goals");
  Vec2 sum = std::accumulate(goals.begin(), goals.end(), Vec2{});
  return sum / double(goals.size());
}

std::vector<const OccupancyGrid*> occupancy_grids(const std::vector<WorldSample>& samples,
                                                  OccupancyGrid WorldSample::*group) {
  std::vector<const OccupancyGrid*> grids;
  for (const WorldSample& s : samples)
    if (!(s.*group).cells.empty()) grids.push_back(&(s.*group));
  return grids;
}

std::vector<int> occupied_counts(const std::vector<const OccupancyGrid*>& grids) {
  require(!grids.empty(), "occupancy counts: no grids");
  const OccupancyGrid& first = *grids.front();
  std::vector<int> counts(first.cells.size(), 0);
  for (const OccupancyGrid* g : grids) {
    require(g->nx == first.nx && g->ny == first.ny && g->nz == first.nz && g->cells.size() == counts.size(),
            "occupancy counts: a {}×{}×{} grid ({} cells) among {}×{}×{} ones", g->nx, g->ny, g->nz, g->cells.size(),
            first.nx, first.ny, first.nz);
    for (size_t i = 0; i < counts.size(); ++i) counts[i] += g->cells[i] != 0;
  }
  return counts;
}

OccupancyGrid majority_occupancy(const std::vector<const OccupancyGrid*>& grids) {
  const std::vector<int> counts = occupied_counts(grids);
  const OccupancyGrid& first = *grids.front();
  OccupancyGrid out{first.nx, first.ny, first.nz, std::vector<uint8_t>(counts.size(), 0)};
  for (size_t i = 0; i < counts.size(); ++i) out.cells[i] = 2 * size_t(counts[i]) >= grids.size();
  return out;
}

WorldPrediction prior_prediction(const std::vector<WorldSample>& train, Vec2 goal) {
  WorldPrediction p;
  p.goal = goal;
  const std::vector<const OccupancyGrid*> now = occupancy_grids(train, &WorldSample::occupancy),
                                          future = occupancy_grids(train, &WorldSample::occupancy_future);
  if (!now.empty()) p.occupancy = majority_occupancy(now);
  if (!future.empty()) p.occupancy_future = majority_occupancy(future);
  return p;
}

double calibrated_detection_threshold(const std::vector<std::vector<AgentPrediction>>& predictions,
                                      const std::vector<std::vector<AgentTarget>>& targets,
                                      const WorldEvalConfig& config) {
  require(predictions.size() == targets.size(), "detection threshold: {} predictions for {} target lists",
          predictions.size(), targets.size());
  double best = 0.95, best_f1 = -1;
  for (int step = 19; step >= 1; --step) {  // 0.95 down to 0.05: a tie keeps the higher threshold
    const double threshold = step / 20.0;  // not 0.05 · step: 0.3, not 0.30000000000000004, in the JSON
    AgentScore score(config, threshold);
    for (size_t i = 0; i < predictions.size(); ++i) score.add(predictions[i], targets[i]);
    if (score.f1() > best_f1) best = threshold, best_f1 = score.f1();
  }
  return best;
}

DetectionThresholds calibrate_detection_thresholds(const std::vector<WorldPrediction>& predictions,
                                                   const std::vector<WorldSample>& samples,
                                                   const WorldEvalConfig& config) {
  require(predictions.size() == samples.size(), "detection thresholds: {} predictions for {} samples",
          predictions.size(), samples.size());
  auto calibrate = [&](std::vector<AgentPrediction> WorldPrediction::*group,
                       std::vector<AgentTarget> WorldSample::*truth) -> std::optional<double> {
    std::vector<std::vector<AgentPrediction>> p;
    std::vector<std::vector<AgentTarget>> t;
    for (size_t i = 0; i < samples.size(); ++i) {
      if ((predictions[i].*group).empty()) continue;
      p.push_back(predictions[i].*group);
      t.push_back(samples[i].*truth);
    }
    if (p.empty()) return std::nullopt;
    return calibrated_detection_threshold(p, t, config);
  };
  return {calibrate(&WorldPrediction::agents, &WorldSample::agents),
          calibrate(&WorldPrediction::agents_future, &WorldSample::agents_future)};
}

namespace {

void add_occupancy_figures(std::map<std::string, double>& out, const std::string& group, const OccupancyScore& s) {
  if (s.samples == 0) return;
  out[group + "_iou"] = s.iou();
  out[group + "_precision"] = s.precision();
  out[group + "_recall"] = s.recall();
}

}  // namespace

std::map<std::string, double> agent_figures(const std::string& group, const AgentScore& s,
                                            const WorldEvalConfig& config) {
  std::map<std::string, double> out;
  if (s.samples() == 0) return out;
  out[group + "_targets"] = double(s.targets());
  out[group + "_detections"] = double(s.detected());
  if (s.detection_threshold()) out[group + "_threshold"] = *s.detection_threshold();
  out[group + "_precision"] = s.precision();
  out[group + "_recall"] = s.recall();
  out[group + "_f1"] = s.f1();
  out[group + "_centre_error_m"] = s.centre_error_m();
  out[group + "_class_accuracy"] = s.class_accuracy();
  out[group + "_map"] = s.mean_average_precision();
  for (int label = 0; label < kAgentNoObject; ++label) {
    double sum = 0;
    for (double threshold : config.ap_thresholds_m) sum += s.average_precision(label, threshold);
    out[group + "_ap_" + to_string(agent_class_of_label(label))] = sum / double(config.ap_thresholds_m.size());
  }
  return out;
}

WorldEvaluator::WorldEvaluator(WorldEvalConfig config, DetectionThresholds thresholds)
    : agents_(config, thresholds.agent), agents_future_(config, thresholds.agent_future), config_(config) {}

void WorldEvaluator::add(const WorldPrediction& prediction, const WorldSample& target) {
  ++samples_;
  if (!target.occupancy.cells.empty()) occupancy_.add(prediction.occupancy, target.occupancy);
  if (!target.occupancy_future.cells.empty())
    occupancy_future_.add(prediction.occupancy_future, target.occupancy_future);
  // An empty agent list is also "no agent in view": a group counts once either side has boxes.
  if (!prediction.agents.empty() || !target.agents.empty()) agents_.add(prediction.agents, target.agents);
  if (!prediction.agents_future.empty() || !target.agents_future.empty())
    agents_future_.add(prediction.agents_future, target.agents_future);
  goal_.add(prediction.goal, target.goal);
}

std::map<std::string, double> WorldEvaluator::figures() const {
  std::map<std::string, double> out{{"samples", double(samples_)}};
  add_occupancy_figures(out, "occ", occupancy_);
  add_occupancy_figures(out, "occ_future", occupancy_future_);
  out.merge(agent_figures("agent", agents_, config_));
  out.merge(agent_figures("agent_future", agents_future_, config_));
  if (goal_.samples > 0) {
    out["goal_l1_m"] = goal_.l1_m();
    out["goal_l2_m"] = goal_.l2_m();
  }
  return out;
}

}  // namespace sgdrive
