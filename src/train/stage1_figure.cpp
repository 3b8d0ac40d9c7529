#include "train/stage1_figure.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include "common/error.h"
#include "report/world_heads_figure.h"
#include "train/stage1_evaluation.h"
#include "train/stage1_run.h"

namespace sgdrive {
namespace {

// The panel's occupancy IoU; "n/a" when neither grid has an occupied cell (world_eval.h: NaN).
std::string iou_text(const WorldFigurePanel& panel) {
  OccupancyScore score;
  score.add(panel.predicted, panel.truth);
  const double iou = score.iou();
  return std::isnan(iou) ? "n/a" : fmt::format("{:.3f}", iou);
}

WorldFigurePanel current_panel(const WorldSample& sample, const WorldPrediction& prediction, const QueryCounts& queries,
                               std::optional<double> threshold) {
  WorldFigurePanel panel;
  panel.label = "t";
  panel.truth = sample.occupancy;
  panel.predicted = prediction.occupancy;
  panel.agents = sample.agents;
  panel.predicted_agents = detections(prediction.agents, threshold);
  if (queries.goal > 0) {
    panel.goal = sample.goal;
    panel.predicted_goal = prediction.goal;
  }
  panel.path = sample.future;
  return panel;
}

// In the future frame's own ego frame (docs/reference/sgdrive.md §6.1 step 3, §6.2), like its targets.
WorldFigurePanel future_panel(const WorldSample& sample, const WorldPrediction& prediction, int future_idx,
                              std::optional<double> threshold) {
  WorldFigurePanel panel;
  panel.label = fmt::format("t+{} s", future_idx);  // one future_idx is 1 s (features/sample.h)
  panel.truth = sample.occupancy_future;
  panel.predicted = prediction.occupancy_future;
  panel.agents = sample.agents_future;
  panel.predicted_agents = detections(prediction.agents_future, threshold);
  return panel;
}

}  // namespace

Image render_world_prediction(const std::string& world_run, const std::string& data, const std::string& token) {
  require(std::filesystem::is_regular_file(std::filesystem::path(world_run) / "config.json"),
          "{}: not a stage-1 run folder (no config.json; `sgdrive train world --out` makes one)", world_run);
  WorldRun run = load_world_run(world_run);
  const FeatureConfig& features = run.config.features;
  const Dataset dataset(data);
  const WorldSample sample = build_world_sample(load_world_sample_scene(dataset, token, features), features);
  const WorldPrediction prediction =
      predict_world(*run.model, {sample}, batch_format(run.config, run.tokenizer, true), 1).at(0);

  WorldFigure figure;
  figure.grid = features.occupancy;
  figure.panels.push_back(current_panel(sample, prediction, features.queries, run.thresholds.agent));
  if (features.queries.dream_world)
    figure.panels.push_back(future_panel(sample, prediction, features.future_idx, run.thresholds.agent_future));
  figure.camera = sample.images.back();
  figure.title = "scene " + token + "  occupancy IoU:";
  for (const WorldFigurePanel& panel : figure.panels) figure.title += " " + panel.label + " " + iou_text(panel);
  return render_world_figure(figure);
}

}  // namespace sgdrive
