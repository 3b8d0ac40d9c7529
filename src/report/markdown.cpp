#include "report/markdown.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "common/config.h"
#include "common/error.h"

namespace sgdrive {
namespace {

// summary["mean"] columns of `sgdrive evaluate` (docs/reference/navsim.md §6, §7) and their names in the NAVSIM
// papers' tables; "score" is PDMS or EPDMS by the summary's metric. The v2 scorer's own pdm_score
// column is EPDMS without EC and before the human filter (docs/reference/navsim.md §7, §12), so it keeps its name.
const std::vector<std::pair<std::string, std::string>> kScoreColumns = {
    {"no_at_fault_collisions", "NC"},
    {"drivable_area_compliance", "DAC"},
    {"driving_direction_compliance", "DDC"},
    {"traffic_light_compliance", "TLC"},
    {"ego_progress", "EP"},
    {"time_to_collision_within_bound", "TTC"},
    {"lane_keeping", "LK"},
    {"history_comfort", "HC"},
    {"two_frame_extended_comfort", "EC"},
    {"comfort", "C"},
    {"pdm_score", "pdm_score"},
    {"score", "score"},
};

std::string escape_cell(const std::string& cell) {
  std::string out;
  for (char c : cell) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

std::string table_row(const std::vector<std::string>& cells) {
  std::string out = "|";
  for (const std::string& c : cells) out += " " + escape_cell(c) + " |";
  return out + "\n";
}

struct Summary {
  std::string metric;
  nlohmann::json mean;
  int64_t scenes = 0, valid = 0;  // the evaluator's counts; equal when every scene was scored
  int64_t reshaped = -1;          // constrained text decoding: answers the format changed (-1: none)
};

Summary read_summary(const std::string& path) {
  const nlohmann::json json = read_json_file(path);
  require(json.is_object() && json.contains("mean") && json["mean"].is_object(), "{}: no object field 'mean'", path);
  require(json.contains("metric") && json["metric"].is_string(), "{}: no string field 'metric'", path);
  for (const auto& [column, value] : json["mean"].items())
    require(value.is_null() || value.is_number(), "{}: field 'mean.{}' is not a number", path, column);
  auto count = [&](const char* field, int64_t absent) {
    if (!json.contains(field)) return absent;
    require(json[field].is_number_integer() && json[field].get<int64_t>() >= 0, "{}: field '{}' is not a count", path,
            field);
    return json[field].get<int64_t>();
  };
  const int64_t scenes = count("scenes", 0);
  int64_t reshaped = -1;
  if (json.contains("agent_counters") && json["agent_counters"].contains("answers_changed_by_the_format")) {
    const nlohmann::json& n = json["agent_counters"]["answers_changed_by_the_format"];
    require(n.is_number() && n.get<double>() >= 0, "{}: field 'agent_counters.answers_changed_by_the_format' is not a count",
            path);
    reshaped = int64_t(n.get<double>());
  }
  return {json["metric"].get<std::string>(), json["mean"], scenes, count("valid", scenes), reshaped};
}

// The columns any summary has: the known ones in kScoreColumns order, then the rest sorted.
std::vector<std::string> present_columns(const std::vector<Summary>& summaries) {
  std::set<std::string> present;
  for (const Summary& s : summaries)
    for (const auto& item : s.mean.items()) present.insert(item.key());
  std::vector<std::string> columns;
  for (const auto& [column, name] : kScoreColumns)
    if (present.erase(column)) columns.push_back(column);
  columns.insert(columns.end(), present.begin(), present.end());
  return columns;
}

std::string column_name(const std::string& column, const std::string& metric) {
  if (column == "score") return metric == "epdms" ? "EPDMS" : metric == "pdms" ? "PDMS" : "score";
  for (const auto& [key, name] : kScoreColumns)
    if (key == column) return name;
  return column;
}

}  // namespace

std::string format_number(double value, int decimals) {
  return std::isnan(value) ? kMissingCell : fmt::format("{:.{}f}", value, decimals);
}

std::string markdown_table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  require(!header.empty(), "markdown table: no columns");
  std::string out = table_row(header) + "|:---|";
  for (size_t c = 1; c < header.size(); ++c) out += "---:|";
  out += "\n";
  for (size_t r = 0; r < rows.size(); ++r) {
    require(rows[r].size() == header.size(), "markdown table: row {} has {} cells, the header {}", r, rows[r].size(),
            header.size());
    out += table_row(rows[r]);
  }
  return out;
}

std::string score_table(const std::vector<ScoreEntry>& entries, double scale, int decimals) {
  std::vector<Summary> summaries;
  for (const ScoreEntry& e : entries) {
    summaries.push_back(read_summary(e.summary_path));
    require(summaries.back().metric == summaries.front().metric, "{}: metric '{}', but {} has '{}'", e.summary_path,
            summaries.back().metric, entries.front().summary_path, summaries.front().metric);
  }
  const std::string metric = summaries.empty() ? "" : summaries.front().metric;
  const std::vector<std::string> columns = present_columns(summaries);
  std::vector<std::string> header{"Agent"};
  for (const std::string& c : columns) header.push_back(column_name(c, metric));
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < entries.size(); ++i) {
    // Means skip the scenes an agent failed on (NAVSIM's valid = False): the name says how many.
    const Summary& summary = summaries[i];
    std::vector<std::string> notes;
    if (summary.valid < summary.scenes) notes.push_back(fmt::format("{} of {} scenes scored", summary.valid, summary.scenes));
    if (summary.reshaped >= 0)
      notes.push_back(fmt::format("{} of {} answers kept in format by constrained decoding", summary.reshaped,
                                  summary.scenes));
    std::vector<std::string> row{notes.empty() ? entries[i].agent
                                               : fmt::format("{} ({})", entries[i].agent, fmt::join(notes, "; "))};
    for (const std::string& c : columns) {
      const nlohmann::json& mean = summaries[i].mean;
      bool has = mean.contains(c) && mean[c].is_number();
      row.push_back(has ? format_number(mean[c].get<double>() * scale, decimals) : kMissingCell);
    }
    rows.push_back(row);
  }
  return markdown_table(header, rows);
}

std::string figures_table(const std::vector<std::pair<std::string, std::map<std::string, double>>>& columns,
                          int decimals) {
  std::set<std::string> names;
  std::vector<std::string> header{"figure"};
  for (const auto& [label, figures] : columns) {
    header.push_back(label);
    for (const auto& item : figures) names.insert(item.first);
  }
  std::vector<std::vector<std::string>> rows;
  for (const std::string& name : names) {
    std::vector<std::string> row{name};
    for (const auto& [label, figures] : columns) {
      auto it = figures.find(name);
      row.push_back(it == figures.end() ? kMissingCell : format_number(it->second, decimals));
    }
    rows.push_back(row);
  }
  return markdown_table(header, rows);
}

}  // namespace sgdrive
