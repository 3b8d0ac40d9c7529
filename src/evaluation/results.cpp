#include "evaluation/results.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

namespace sgdrive {

const std::vector<std::string>& metric_columns(Metric metric) {
  static const std::vector<std::string> pdms = {
      "no_at_fault_collisions", "drivable_area_compliance", "driving_direction_compliance", "ego_progress",
      "time_to_collision_within_bound", "comfort", "score"};
  static const std::vector<std::string> epdms = {
      "no_at_fault_collisions", "drivable_area_compliance", "driving_direction_compliance",
      "traffic_light_compliance", "ego_progress", "time_to_collision_within_bound", "lane_keeping",
      "history_comfort", "two_frame_extended_comfort", "pdm_score", "score"};
  return metric == Metric::epdms ? epdms : pdms;
}

std::vector<double> pdms_values(const ProposalScore& p) {
  const PdmSubScores& s = p.sub;
  return {s.no_collision, s.drivable_area, s.driving_direction, s.ego_progress, s.time_to_collision, s.comfort, p.score};
}

std::vector<double> epdms_values(const EpdmsProposal& p) {
  const EpdmsSubScores& s = p.sub;
  return {s.no_collision, s.drivable_area,  s.driving_direction, s.traffic_light,    s.ego_progress, s.time_to_collision,
          s.lane_keeping, s.history_comfort, s.extended_comfort, p.pdm_score, p.score};
}

std::string results_csv(const std::vector<SceneRow>& rows, Metric metric) {
  const std::vector<std::string>& columns = metric_columns(metric);
  std::string out = "token,valid";
  for (const auto& c : columns) out += "," + c;
  out += ",pdm_reference\n";
  for (const SceneRow& r : rows) {
    out += fmt::format("{},{}", r.token, r.valid ? "True" : "False");
    for (size_t c = 0; c < columns.size(); ++c)
      out += r.valid && !std::isnan(r.values[c]) ? fmt::format(",{}", r.values[c]) : ",";
    out += r.valid ? fmt::format(",{}\n", r.reference_available ? 1 : 0) : ",\n";
  }
  return out;
}

nlohmann::json results_summary(const std::vector<SceneRow>& rows, Metric metric,
                               const std::map<std::string, double>& agent_counters) {
  const std::vector<std::string>& columns = metric_columns(metric);
  std::vector<double> sums(columns.size(), 0);
  std::vector<int> counts(columns.size(), 0);
  int valid = 0, without_reference = 0;
  for (const SceneRow& r : rows) {
    if (!r.valid) continue;
    ++valid;
    without_reference += !r.reference_available;
    for (size_t c = 0; c < sums.size(); ++c)
      if (!std::isnan(r.values[c])) {
        sums[c] += r.values[c];
        ++counts[c];
      }
  }
  nlohmann::json summary = {{"metric", metric_name(metric)}, {"scenes", rows.size()}, {"valid", valid}};
  for (size_t c = 0; c < sums.size(); ++c)
    summary["mean"][columns[c]] = counts[c] > 0 ? nlohmann::json(sums[c] / counts[c]) : nlohmann::json(nullptr);
  if (without_reference > 0)
    summary["warnings"].push_back(fmt::format(
        "{} of {} scenes have no PDM-Closed reference: their EP uses the 'best progress <= 5 m' branch, "
        "so EP and score are not comparable with NAVSIM's",
        without_reference, valid));
  summary["scenes_without_reference"] = without_reference;
  for (const auto& [name, value] : agent_counters) summary["agent_counters"][name] = value;
  return summary;
}

std::string summary_path(const std::string& csv_path) {
  return std::filesystem::path(csv_path).replace_extension(".json").string();
}

std::string metric_out_path(const std::string& out, const std::string& metric) {
  std::filesystem::path path(out);
  return path.replace_filename(path.stem().string() + "-" + metric + ".csv").string();
}

Submission plans_submission(const std::vector<std::string>& tokens, const std::vector<std::optional<Trajectory>>& plans,
                            const SubmissionTeam& team, SubmissionLayout layout) {
  Submission submission;
  submission.team = team;
  submission.layout = layout;
  for (size_t i = 0; i < tokens.size(); ++i)
    if (plans[i]) submission.first_stage[tokens[i]] = *plans[i];
  return submission;
}

}  // namespace sgdrive
