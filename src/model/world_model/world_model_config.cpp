#include "model/world_model/world_model_config.h"

#include "common/presets.h"

namespace sgdrive::world_model {

const char* query_group_name(QueryGroup group) {
  switch (group) {
    case QueryGroup::kOcc: return "occ";
    case QueryGroup::kAgent: return "agent";
    case QueryGroup::kGoal: return "goal";
    case QueryGroup::kOccFuture: return "occ_future";
    case QueryGroup::kAgentFuture: return "agent_future";
  }
  return "?";
}

int group_tokens(const QueryCounts& counts, QueryGroup group) {
  switch (group) {
    case QueryGroup::kOcc: return counts.occ;
    case QueryGroup::kAgent: return counts.agent;
    case QueryGroup::kGoal: return counts.goal;
    case QueryGroup::kOccFuture: return counts.dream_world ? counts.occ : 0;
    case QueryGroup::kAgentFuture: return counts.dream_world ? counts.agent : 0;
  }
  return 0;
}

void read_config(ConfigReader& r, WorldEncoderConfig& c) {
  r.get("layers", c.layers, 0, 64);
  r.get("heads", c.heads, 1, 256);
  r.get("ego_dim", c.ego_dim, 1, 1024);
  r.get("history_dim", c.history_dim, 1, 1024);
  r.get("residual", c.residual);
  r.finish();
}

void read_config(ConfigReader& r, MaskConfig& c) {
  std::string mode = c.mode == MaskMode::kCausal ? "causal" : "structured";
  r.get("mode", mode);
  if (mode == "causal")
    c.mode = MaskMode::kCausal;
  else if (mode == "structured")
    c.mode = MaskMode::kStructured;
  else
    fail("{}: field 'mode' = '{}' must be 'causal' or 'structured'", r.where(), mode);
  r.get("block_delimiters", c.block_delimiters);
  r.finish();
}

// GroupNorm groups of §6.1: 32, or C/4 when C ≤ 32.
static bool group_norm_fits(int channels) {
  return channels > 32 ? channels % 32 == 0 : channels >= 4 && channels % 4 == 0;
}

void read_config(ConfigReader& r, OccupancyDecoderConfig& c) {
  r.get("token_grid", c.token_grid, 1, 1024);
  r.get("token_channels", c.token_channels, 1, 65536);
  r.get("channels", c.channels);
  r.get("res_blocks", c.res_blocks, 1, 16);
  r.get("attention_levels", c.attention_levels);
  r.get("out_x", c.out_x, 1, 4096);
  r.get("out_y", c.out_y, 1, 4096);
  r.get("out_z", c.out_z, 1, 1024);
  r.get("voxel_prior", c.voxel_prior);
  r.finish();
  require(!c.channels.empty(), "{}: field 'channels' must list at least one level", r.where());
  for (int ch : c.channels)
    require(group_norm_fits(ch),
            "{}: field 'channels' holds {}: a width must be a multiple of 32, or of 4 when at most 32 "
            "(GroupNorm groups, docs/reference/sgdrive.md §6.1)",
            r.where(), ch);
  for (int level : c.attention_levels)
    require(level >= 0 && level < static_cast<int>(c.channels.size()),
            "{}: field 'attention_levels' holds {}, not a level index below {}", r.where(), level, c.channels.size());
}

void read_config(ConfigReader& r, OccupancyLossConfig& c) {
  r.get("free_weight", c.free_weight, 0.0, 1e6);
  r.get("occupied_weight", c.occupied_weight, 0.0, 1e6);
  r.get("free_per_occupied", c.free_per_occupied, 0.0, 1e6);
  r.finish();
  require(c.free_weight + c.occupied_weight > 0, "{}: the class weights must not both be 0", r.where());
}

void read_config(ConfigReader& r, AgentHeadConfig& c) {
  r.get("state_hidden", c.state_hidden);
  r.get("class_hidden", c.class_hidden);
  r.get("x_max", c.x_max, 1e-3, 1e4);
  r.get("y_max", c.y_max, 1e-3, 1e4);
  r.get("query_selection", c.query_selection);
  r.get("reference_offset_m", c.reference_offset_m, 1e-3, 1000.0);
  r.get("selection_suppression_m", c.selection_suppression_m, 0.0, 1000.0);
  r.get("future_selection", c.future_selection);
  r.get("future_horizon_s", c.future_horizon_s, 0.0, 100.0);
  r.finish();
  require(!c.future_selection || c.query_selection, "{}: future_selection needs query_selection", r.where());
  for (const auto* widths : {&c.state_hidden, &c.class_hidden})
    for (int w : *widths) require(w >= 1, "{}: hidden widths must be positive (got {})", r.where(), w);
}

void read_config(ConfigReader& r, AgentLossConfig& c) {
  r.get("match_class_weight", c.match_class_weight, 0.0, 1e6);
  r.get("match_xy_weight", c.match_xy_weight, 0.0, 1e6);
  r.get("no_object_weight", c.no_object_weight, 0.0, 1e6);
  r.get("match_no_object", c.match_no_object);
  r.finish();
}

void read_config(ConfigReader& r, GoalHeadConfig& c) {
  r.get("stages", c.stages, 0, 64);
  r.get("linears_per_stage", c.linears_per_stage, 1, 64);
  r.get("output_scale_m", c.output_scale_m, 1e-3, 1e3);
  r.finish();
}

void read_config(ConfigReader& r, LossWeights& c) {
  r.get("text", c.text, 0.0, 1e6);
  r.get("occ", c.occ, 0.0, 1e6);
  r.get("agent", c.agent, 0.0, 1e6);
  c.agent_future = c.agent;
  r.get("agent_future", c.agent_future, 0.0, 1e6);
  r.get("goal", c.goal, 0.0, 1e6);
  r.finish();
}

static FusionMode parse_fusion_mode(const std::string& text, const std::string& where) {
  if (text == "concat") return FusionMode::kConcat;
  if (text == "progressive") return FusionMode::kProgressive;
  if (text == "dedicated") return FusionMode::kDedicated;
  fail("{}: field 'fusion_mode' = '{}' must be 'concat', 'progressive' or 'dedicated'", where, text);
}

void read_config(ConfigReader& r, WorldModelConfig& c) {
  r.get("name", c.name);
  r.get("hidden", c.hidden, 1, 65536);
  r.get("linear_init_std", c.linear_init_std, 0.0, 1.0);
  r.section("queries", c.queries);
  r.section("encoder", c.encoder);
  r.section("mask", c.mask);
  std::string fusion = "concat";
  r.get("fusion_mode", fusion);
  c.fusion_mode = parse_fusion_mode(fusion, r.where());
  r.section("occupancy", c.occupancy);
  r.section("occupancy_loss", c.occupancy_loss);
  r.section("agent", c.agent);
  r.section("agent_loss", c.agent_loss);
  r.section("goal", c.goal);
  r.section("loss_weights", c.loss_weights);
  r.finish();

  const std::string& at = r.where();
  require(c.hidden % c.encoder.heads == 0, "{}: hidden {} is not a multiple of encoder.heads {}", at, c.hidden,
          c.encoder.heads);
  require(c.hidden % 2 == 0, "{}: hidden {} must be even (the encoder's d/2 bottleneck, §4.2)", at, c.hidden);
  require(c.queries.occ == 0 || c.queries.occ == c.occupancy.tokens(),
          "{}: queries.occ_tokens {} must be occupancy.token_grid² = {} (or 0 to disable the scene group)", at,
          c.queries.occ, c.occupancy.tokens());
}

WorldModelConfig load_world_model_config(const std::string& name_or_path) {
  PresetJson source = load_preset_json("world_model", name_or_path, "world-model config");
  ConfigReader reader(std::move(source.json), source.where);
  WorldModelConfig config;
  read_config(reader, config);
  return config;
}

std::vector<std::string> builtin_world_model_configs() { return builtin_preset_names("world_model"); }

std::vector<std::vector<QueryGroup>> fusion_key_groups(FusionMode mode, int layers) {
  using G = QueryGroup;
  if (mode == FusionMode::kConcat)
    return std::vector<std::vector<G>>(layers, std::vector<G>(kAllQueryGroups.begin(), kAllQueryGroups.end()));
  require(layers == 8, "fusion_mode {}: defined for 8 cross-attention layers (docs/reference/sgdrive.md §11), not {}",
          mode == FusionMode::kProgressive ? "progressive" : "dedicated", layers);
  if (mode == FusionMode::kProgressive) {
    const std::vector<G> scene = {G::kOcc}, agent = {G::kOcc, G::kAgent}, goal = {G::kOcc, G::kAgent, G::kGoal},
                         all(kAllQueryGroups.begin(), kAllQueryGroups.end());
    return {scene, scene, agent, agent, goal, goal, all, all};
  }
  return {{G::kOcc}, {G::kAgent}, {G::kGoal}, {G::kOccFuture}, {G::kAgentFuture}, {G::kOcc}, {G::kAgent},
          {G::kOccFuture}};
}

}  // namespace sgdrive::world_model
