#include "model/planner/planner_config.h"

#include <algorithm>
#include <utility>

#include "common/presets.h"

namespace sgdrive::planner {

using world_model::FusionMode;
using world_model::QueryGroup;

namespace {

// The §11 names (world_model_config.cpp keeps its own parser of them private).
constexpr std::pair<FusionMode, const char*> kFusionModes[] = {
    {FusionMode::kConcat, "concat"}, {FusionMode::kProgressive, "progressive"}, {FusionMode::kDedicated, "dedicated"}};

const char* fusion_mode_name(FusionMode mode) {
  for (const auto& [m, name] : kFusionModes)
    if (m == mode) return name;
  return "?";
}

FusionMode parse_fusion_mode(const std::string& text, const std::string& where) {
  for (const auto& [mode, name] : kFusionModes)
    if (text == name) return mode;
  fail("{}: field 'fusion_mode' = '{}' must be 'concat', 'progressive' or 'dedicated'", where, text);
}

QueryGroup parse_group(const std::string& text, const std::string& where) {
  for (QueryGroup g : world_model::kAllQueryGroups)
    if (text == world_model::query_group_name(g)) return g;
  fail("{}: field 'condition_groups' holds '{}', not one of occ, agent, goal, occ_future, agent_future", where, text);
}

std::vector<std::string> group_names(const std::vector<QueryGroup>& groups) {
  std::vector<std::string> names;
  for (QueryGroup g : groups) names.push_back(world_model::query_group_name(g));
  return names;
}

}  // namespace

std::vector<std::vector<QueryGroup>> PlannerConfig::cross_key_groups() const {
  std::vector<std::vector<QueryGroup>> layers_groups = world_model::fusion_key_groups(fusion_mode, cross_layers());
  for (auto& groups : layers_groups)
    groups.erase(std::remove_if(groups.begin(), groups.end(),
                                [&](QueryGroup g) {
                                  return std::find(condition_groups.begin(), condition_groups.end(), g) ==
                                         condition_groups.end();
                                }),
                 groups.end());
  return layers_groups;
}

void read_config(ConfigReader& r, PlannerConfig& c) {
  r.get("name", c.name);
  r.get("width", c.width, 2, 65536);
  r.get("heads", c.heads, 1, 1024);
  r.get("layers", c.layers, 2, 256);
  r.get("cond_dim", c.cond_dim, 1, 65536);
  r.get("status_dim", c.status_dim, 1, 1024);
  r.get("history_dim", c.history_dim, 1, 1024);
  r.get("poses", c.poses, 1, 64);
  r.get("mlp_hidden", c.mlp_hidden, 1, 65536);
  r.get("output_dim", c.output_dim, 1, 65536);
  r.get("timestep_channels", c.timestep_channels, 4, 65536);
  r.get("rope_theta", c.rope_theta, 1.0, 1e9);
  r.get("diffusion_steps", c.diffusion_steps, 2, 100000);
  r.get("ddim_steps", c.ddim_steps, 1, c.diffusion_steps);
  r.get("eta", c.eta, 0.0, 1.0);
  std::string init = c.init_mode == InitMode::kGaussian ? "gaussian" : "learned_prior";
  r.get("init_mode", init);
  if (init == "gaussian")
    c.init_mode = InitMode::kGaussian;
  else if (init == "learned_prior")
    c.init_mode = InitMode::kLearnedPrior;
  else
    fail("{}: field 'init_mode' = '{}' must be 'gaussian' or 'learned_prior'", r.where(), init);
  r.get("t_trunc", c.t_trunc, 1, c.diffusion_steps - 1);
  r.get("prior_loss_weight", c.prior_loss_weight, 0.0, 1e6);
  std::string fusion = fusion_mode_name(c.fusion_mode);
  r.get("fusion_mode", fusion);
  c.fusion_mode = parse_fusion_mode(fusion, r.where());
  std::vector<std::string> groups = group_names(c.condition_groups);
  r.get("condition_groups", groups);
  c.condition_groups.clear();
  for (const std::string& g : groups) c.condition_groups.push_back(parse_group(g, r.where()));
  // Group order (the order of H, §8.1), whatever order the file lists them in.
  std::sort(c.condition_groups.begin(), c.condition_groups.end());
  c.condition_groups.erase(std::unique(c.condition_groups.begin(), c.condition_groups.end()), c.condition_groups.end());
  r.finish();

  const std::string& at = r.where();
  require(c.width % c.heads == 0, "{}: width {} is not a multiple of heads {}", at, c.width, c.heads);
  require(c.head_dim() % 2 == 0, "{}: head dim {} must be even (RoPE rotates pairs, §8.3)", at, c.head_dim());
  require(c.timestep_channels % 2 == 0, "{}: timestep_channels {} must be even (sin | cos halves)", at,
          c.timestep_channels);
  require(c.layers % 2 == 0, "{}: layers {} must be even (self- and cross-attention blocks alternate, §8.3)", at,
          c.layers);
  require(!c.condition_groups.empty(), "{}: field 'condition_groups' must name at least one group", at);
  require(c.fusion_mode == FusionMode::kConcat || c.cross_layers() == 8,
          "{}: fusion_mode '{}' is defined for 8 cross-attention layers (16 blocks, docs/reference/sgdrive.md §11), not {}", at,
          fusion_mode_name(c.fusion_mode), c.cross_layers());
  const auto key_groups = c.cross_key_groups();
  for (size_t layer = 0; layer < key_groups.size(); ++layer)
    require(!key_groups[layer].empty(),
            "{}: with fusion_mode '{}', cross-attention layer {} sees none of the condition_groups", at,
            fusion_mode_name(c.fusion_mode), layer + 1);
}

PlannerConfig load_planner_config(const std::string& name_or_path) {
  PresetJson source = load_preset_json("planner", name_or_path, "planner config");
  ConfigReader reader(std::move(source.json), source.where);
  PlannerConfig config;
  read_config(reader, config);
  return config;
}

std::vector<std::string> builtin_planner_configs() { return builtin_preset_names("planner"); }

}  // namespace sgdrive::planner
