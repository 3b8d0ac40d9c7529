// sgdrive info: what a data set holds.
#include <fmt/format.h>

#include <filesystem>
#include <set>

#include "cli/commands.h"
#include "scene/dataset.h"

namespace sgdrive::cli {
namespace {

void print_dataset_info(const std::string& path) {
  Dataset data(path);
  fmt::print("data set  {}  ({:.1f} MB)\n", path, std::filesystem::file_size(path) / 1e6);
  nlohmann::json info = data.info();
  if (info.contains("preset")) fmt::print("generator {} preset '{}', seed {}\n", info.value("generator", "?"),
                                          info["preset"].get<std::string>(), info.value("seed", uint64_t(0)));

  std::vector<FilteredScene> filtered = data.filtered();
  std::map<std::string, std::map<std::string, int>> filtered_by;  // split -> reason -> count
  for (const auto& f : filtered) filtered_by[f.split][f.reason]++;

  fmt::print("\n{:<8} {:>6} {:>8} {:>9}\n", "split", "logs", "scenes", "filtered");
  for (const auto& split : data.splits()) {
    int n = 0;
    for (const auto& [reason, count] : filtered_by[split]) n += count;
    fmt::print("{:<8} {:>6} {:>8} {:>9}\n", split, data.log_names(split).size(), data.scene_tokens(split).size(), n);
  }

  auto counts = data.agent_counts();
  std::set<std::string> classes;
  for (const auto& [split, by_class] : counts)
    for (const auto& [cls, n] : by_class) classes.insert(cls);
  fmt::print("\nannotated agents (boxes over all frames)\n{:<16}", "class");
  for (const auto& [split, by_class] : counts) fmt::print(" {:>10}", split);
  fmt::print("\n");
  for (const auto& cls : classes) {
    fmt::print("{:<16}", cls);
    for (auto& [split, by_class] : counts) fmt::print(" {:>10}", by_class[cls]);
    fmt::print("\n");
  }

  if (!filtered.empty()) {
    fmt::print("\nfiltered scenes and why (the synthetic world: trivial, docs/reference/simworld.md §4; NAVSIM: no route)\n");
    for (const auto& [split, reasons] : filtered_by)
      for (const auto& [reason, count] : reasons) fmt::print("  {:<8} {:<20} {:>7}\n", split, reason, count);
  }
  fmt::print("\nsensors\n");
  const auto sensors = data.sensor_summary();
  if (sensors.empty()) fmt::print("  none\n");
  for (const auto& [name, description] : sensors) fmt::print("  {:<8} {}\n", name, description);
}

}  // namespace

void add_info(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  auto list = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("info", "Summarise a data set: scenes per split, agents per class, "
                                             "filtered scenes and why, sensor resolutions");
  cmd->add_option("--data", *path, "Data set file")->required();
  cmd->add_option("--list", *list, "Print the scene tokens of this split instead, one per line");
  cmd->callback([path, list] {
    if (list->empty()) return print_dataset_info(*path);
    Dataset data(*path);
    for (const auto& token : data.scene_tokens(*list)) fmt::print("{}\n", token);
  });
}

}  // namespace sgdrive::cli
