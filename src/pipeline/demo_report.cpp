#include "pipeline/demo_report.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/image.h"
#include "evaluation/results.h"
#include "report/bev.h"
#include "report/markdown.h"
#include "report/plot.h"
#include "scene/dataset.h"

namespace sgdrive {

namespace fs = std::filesystem;

std::string eval_path(const std::string& out, const std::string& label) { return out + "/eval/" + label + ".csv"; }

namespace {

// One metric's CSV of an agent: OUT/eval/<label>-<metric>.csv.
std::string metric_eval_path(const std::string& out, const std::string& label, const std::string& metric) {
  return metric_out_path(eval_path(out, label), metric);
}

// A score-table row: `label` and the summary JSON beside the metric's CSV.
ScoreEntry score_entry(const std::string& label, const std::string& csv) {
  return {label, fs::path(csv).replace_extension(".json").string()};
}

// The training curves of one run log as a PNG, smoothed over their raw values; returns its file
// name inside OUT/figures.
std::string plot_run(const std::string& out, const std::string& log, const std::string& name,
                     const std::vector<std::string>& keys, bool log_y, const std::string& y_label = "loss",
                     double smoothing = 0.9) {
  const std::string file = "figures/" + name + ".png";
  PlotOptions options;
  options.title = name;
  options.x_label = "step";
  options.y_label = y_label;
  options.log_y = log_y;
  options.smoothing = smoothing;
  write_png(out + "/" + file, plot_lines(read_jsonl_series(log, keys), options));
  return file;
}

// A figure with its one-line caption: what to look at.
std::string figure(const std::string& file, const std::string& caption) {
  return "![" + caption + "](" + file + ")\n\n" + caption + "\n\n";
}

// Bird's-eye figures of a few test scenes with every learned agent's plan beside the log.
std::vector<std::string> scene_figures(const std::string& out, const Dataset& data, const std::vector<DemoAgent>& agents,
                                       int count) {
  std::vector<std::pair<std::string, std::unique_ptr<Agent>>> planners;  // label, agent
  for (const DemoAgent& a : agents)
    if (!a.checkpoint.empty()) planners.emplace_back(a.label, make_agent(a.agent, a.checkpoint, a.options));
  const std::vector<uint32_t> colours = {0x1f77b4, 0xff7f0e, 0xd62728, 0x9467bd};
  std::vector<std::string> files;
  const std::vector<std::string> tokens = data.scene_tokens("test");
  for (int i = 0; i < count && !tokens.empty(); ++i) {
    const std::string& token = tokens[size_t(i) * tokens.size() / size_t(count)];
    SensorRequest sensors{{"cam_f0"}, false, {0, 1, 2, 3}};
    const Scene scene = data.scene(token, sensors);
    std::vector<BevTrajectory> extra;
    for (size_t k = 0; k < planners.size(); ++k) try {
        extra.push_back({plan_scene(*planners[k].second, scene), planners[k].first, colours[k % colours.size()]});
      } catch (const Error& e) {  // a text answer without a trajectory: the figure goes without it
        spdlog::warn("figure of scene {}: no {} plan: {}", token, planners[k].first, e.what());
      }
    files.push_back("figures/scene-" + token + ".png");
    write_png(out + "/" + files.back(), render_scene_figure(scene, {}, extra));
  }
  return files;
}

// The ablation tables: the stage-2 agent of the demo, then one row per switch.
std::string ablation_tables(const std::string& out, const std::vector<AblationResult>& ablations) {
  std::string md = "\n## Ablations (docs/reference/sgdrive.md §11), stage 2\n\nEach switch retrains what it changes (stage 1 "
                   "too for `mask_mode`) and is scored like `sgdrive_il`.\n";
  for (const std::string metric : {"pdms", "epdms"}) {
    std::vector<ScoreEntry> entries = {score_entry("sgdrive_il (as configured)", metric_eval_path(out, "sgdrive_il", metric))};
    for (const AblationResult& a : ablations) entries.push_back(score_entry(a.label, metric_out_path(a.eval_csv, metric)));
    md += "\n### " + std::string(metric == "pdms" ? "PDMS" : "EPDMS") + "\n\n" + score_table(entries) + "\n";
  }
  return md;
}

// The stage-1 figures a reader looks at first, by their names in eval-<split>.json.
const std::vector<std::pair<std::string, std::string>> kStage1Rows = {
    {"occupancy IoU, now", "occ_iou"},
    {"occupancy IoU, t+1 s", "occ_future_iou"},
    {"goal L1 (m)", "goal_l1_m"},
    {"agents now: precision", "agent_precision"},
    {"agents now: recall", "agent_recall"},
    {"agents now: mAP", "agent_map"},
    {"agents t+1 s: recall", "agent_future_recall"},
    {"agents t+1 s: mAP", "agent_future_map"},
};

// The stage-1 evaluation split into the model's figures and each reference's (evaluate_world's
// key prefixes), as named table columns.
std::vector<std::pair<std::string, std::map<std::string, double>>> stage1_columns(
    const std::map<std::string, double>& evaluation) {
  std::map<std::string, double> model, baseline, prior, held, held_truth;
  // evaluate_world's prefixes, "held_truth_" before "held_".
  const std::pair<std::string, std::map<std::string, double>*> references[] = {
      {"baseline_", &baseline}, {"prior_", &prior}, {"held_truth_", &held_truth}, {"held_", &held}};
  for (const auto& [name, value] : evaluation) {
    const auto* r = std::find_if(std::begin(references), std::end(references),
                                 [&](const auto& r) { return name.rfind(r.first, 0) == 0; });
    if (r == std::end(references)) model[name] = value;
    else (*r->second)[name.substr(r->first.size())] = value;
  }
  return {{"SGDrive stage 1", model},
          {"trivial baseline", baseline},
          {"train prior", prior},
          {"current detections held still", held},
          {"true agents held still", held_truth}};
}

// The readable short table: one row per kStage1Rows entry, one column per figure set.
std::string stage1_summary(const std::vector<std::pair<std::string, std::map<std::string, double>>>& columns) {
  std::vector<std::string> header = {"figure"};
  for (const auto& [name, figures] : columns) header.push_back(name);
  std::vector<std::vector<std::string>> rows;
  for (const auto& [label, key] : kStage1Rows) {
    std::vector<std::string> row = {label};
    for (const auto& [name, figures] : columns) {
      auto it = figures.find(key);
      row.push_back(format_number(it == figures.end() ? std::nan("") : it->second, 3));
    }
    rows.push_back(row);
  }
  return markdown_table(header, rows);
}

}  // namespace

void write_report(const std::string& out, const std::string& data_path, const std::vector<DemoAgent>& agents,
                  const WorldTrainReport& world, const std::vector<AblationResult>& ablations, int figures) {
  std::string md = "# sgdrive demo\n\nEvery agent on the test split of `" + data_path +
                   "`, one plan per scene, scores × 100 with NAVSIM's sub-scores.\n";
  for (const std::string metric : {"pdms", "epdms"}) {
    std::vector<ScoreEntry> entries;
    for (const DemoAgent& a : agents) entries.push_back(score_entry(a.label, metric_eval_path(out, a.label, metric)));
    md += "\n## " + std::string(metric == "pdms" ? "PDMS (NAVSIM v1.1)" : "EPDMS (NAVSIM v2)") + "\n\n" +
          score_table(entries) + "\n";
  }
  md += "\n`sgdrive_il`: SGDrive's planner after stage 2 (imitation); `sgdrive`: after stage 3 (RL on the PDM "
        "score); `sgdrive_text`: the stage-1 model's own text trajectory (the paper's Table 3), decoded greedily over "
        "the tokens that keep it in the trained answer format (`--text-decoding constrained`; the row says how many "
        "answers that changed). Per-scene rows: `eval/<agent>-pdms.csv`, `eval/<agent>-epdms.csv`.\n";
  if (!ablations.empty()) md += ablation_tables(out, ablations);

  const auto columns = stage1_columns(world.evaluation);
  md += "\n## Stage 1: the world heads on the test split\n\nAgainst a trivial baseline (all-free occupancy, no "
        "detections, the train split's mean goal) and the train prior (each voxel occupied where at least half of "
        "the train grids are). For the agents at t+1 s, two references that know no motion of the agents: the "
        "model's current detections seen from where the ego will be, and the true current agents seen so.\n\n" +
        stage1_summary(columns) +
        "\n<details><summary>Every stage-1 figure (<code>runs/world/eval-test.json</code>)</summary>\n\n" +
        figures_table(columns) + "\n</details>\n";
  const std::string runs = out + "/runs", vision = runs + "/world/vision";
  if (fs::exists(vision + "/eval-test.json")) {
    const nlohmann::json figures = read_json_file(vision + "/eval-test.json");
    std::map<std::string, double> cells;
    for (const auto& [name, value] : figures.items()) cells[name] = value.is_number() ? value.get<double>() : std::nan("");
    md += "\nThe vision pretraining's read-out on the test split's current frames (one cell per visual token, "
          "labelled with the agent whose box covers it):\n\n" +
          figures_table({{"read-out", cells}}) + "\n";
  }
  md += "\n## Training curves\n\nSmoothed (exponential moving average, weight 0.9) over the raw values, in a "
        "lighter line.\n\n";
  md += figure(plot_run(out, runs + "/ego_mlp/log.jsonl", "ego_mlp", {"loss"}, false),
               "The ego-status MLP's L1 loss: it should fall and flatten.");
  if (fs::exists(vision + "/log.jsonl"))
    md += figure(plot_run(out, vision + "/log.jsonl", "vision", {"ce", "l1"}, true),
                 "Vision pretraining: the read-out's class CE and box L1 per visual token, both falling.");
  md += figure(plot_run(out, runs + "/world/stage1a/log.jsonl", "stage1a", {"text"}, false),
               "Stage 1a: the driving-QA text loss.");
  md += figure(plot_run(out, runs + "/world/stage1b/log.jsonl", "stage1b",
                        {"text", "occ", "occ_future", "agent", "agent_future", "goal"}, true),
               "Stage 1b: each head's loss (log scale); the goal and occupancy should fall the most.");
  md += figure(plot_run(out, runs + "/planner/log.jsonl", "stage2", {"epsilon"}, true),
               "Stage 2: the planner's diffusion (ε-prediction) loss.");
  const std::string rft_log = runs + "/rft/log.jsonl";
  md += figure(plot_run(out, rft_log, "stage3", {"pdms"}, false, "rollout PDMS"),
               "Stage 3: the mean PDMS of the training rollouts (noisy: each step draws new scenes and noise).");
  if (!read_jsonl_series(rft_log, {"eval.pdms"})[0].x.empty())
    md += figure(plot_run(out, rft_log, "stage3-held-out", {"eval.pdms"}, false, "held-out PDMS", 0),
                 "Stage 3: the policy's PDMS on the held-out test scenes after each epoch, one plan per scene "
                 "with fixed noise; where it started, the stage-2 planner, is the `sgdrive_il` row above.");
  md += "\n## Scenes\n\nThe log's future (green) and each learned agent's plan.\n\n";
  const Dataset data(data_path);
  for (const std::string& file : scene_figures(out, data, agents, figures)) md += "![scene](" + file + ")\n";
  write_file_atomic(out + "/report.md", md);
}

}  // namespace sgdrive
