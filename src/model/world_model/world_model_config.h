// Sizes and switches of SGDrive's world model (docs/reference/sgdrive.md §4–§7, §11): the query banks and their
// encoder, the attention mask, the occupancy / agent / goal heads and the stage-1 loss weights.
// Torch-free, so the CLI can read and print it.
//
// Presets in configs/world_model/<name>.json: `sgdrive-2b` (the paper's sizes, d = 1536) and `tiny`
// (d = 256, the width of the tiny VLM's LLM; trains on a 2-core CPU).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "common/config.h"
#include "features/prompt.h"

namespace sgdrive::world_model {

// The five query groups, in sequence order (§4.1): current scene, current agents, goal, future
// scene, future agents.
enum class QueryGroup { kOcc = 0, kAgent, kGoal, kOccFuture, kAgentFuture };
inline constexpr int kQueryGroups = 5;
inline constexpr std::array<QueryGroup, kQueryGroups> kAllQueryGroups = {
    QueryGroup::kOcc, QueryGroup::kAgent, QueryGroup::kGoal, QueryGroup::kOccFuture, QueryGroup::kAgentFuture};
const char* query_group_name(QueryGroup group);
// Tokens of `group` under `counts` (the future groups are 0 without dream_world).
int group_tokens(const QueryCounts& counts, QueryGroup group);

// §4.2: the visual cross-attention stack (per bank) and the ego / history fusion MLPs.
struct WorldEncoderConfig {
  int layers = 4;
  int heads = 8;          // torch MultiheadAttention heads over width d
  int ego_dim = 11;       // §2.3: command one-hot 4 | acceleration 2 | pose 3 | velocity 2
  int history_dim = 12;   // §2.4: 4 poses × (x, y, ψ)
  // false (the released code): no residual connections. At the §4.2 initialisation each layer
  // then shrinks the queries ~100×, so from the second layer on the attention is uniform and every
  // query of a bank leaves the encoder with the same vector: a group's queries differ only by
  // their RoPE positions until training grows the weights. true wraps each of the three sublayers
  // as a post-norm transformer does, q ← LayerNorm(q + sublayer(q)), keeping the bank's per-query
  // identity (the tiny preset, which must learn to tell its agent queries apart in a few hundred
  // steps). The norm matters: a bare residual stack trained from scratch at the tiny preset's
  // learning rates grew its output to rms ~3·10⁴ against token embeddings of rms ~0.2, and the
  // LLM's query states no longer told scenes apart.
  bool residual = false;
};

// §5: causal = the plain causal + padding mask; structured = the block-wise mask of §5.1.
enum class MaskMode { kCausal, kStructured };
struct MaskConfig {
  MaskMode mode = MaskMode::kStructured;
  // §5.1 "delimiter leakage": false (the released code) lets the future queries see the tokens
  // between the world and dream blocks, which see every current query; true hides those tokens
  // from the future groups.
  bool block_delimiters = false;
};

// §11 fusion_mode: which query groups the planner's cross-attention layers see. Concat (c) is the
// released code; progressive (a) and dedicated (b) are the [D] mappings over 8 layers.
enum class FusionMode { kConcat, kProgressive, kDedicated };

// §6.1 Decoder2D. `channels` lists the width of each resolution level, coarsest first (the 2b
// decoder: 512 @25², 256 @50², 128 @100²); level k > 0 is the output size divided by
// 2^(levels−1−k), rounded up, and the coarsest level runs at the token grid.
struct OccupancyDecoderConfig {
  int token_grid = 25;       // scene tokens form a token_grid × token_grid map (row-major)
  int token_channels = 256;  // `project` output width per token
  std::vector<int> channels = {512, 256, 128};
  int res_blocks = 2;                 // ResBlocks per level
  std::vector<int> attention_levels = {1};  // levels whose ResBlocks are each followed by an Attn block
  int out_x = 100, out_y = 100, out_z = 16;  // voxel grid (B, 2, X, Y, Z)
  // Not in the released code: a learned logit offset per voxel on the occupied class, which the
  // training run starts at the train split's per-voxel log-odds (set_voxel_prior), so the decoder
  // starts as the train prior and learns how a scene departs from it. The targets keep the LiDAR's
  // ground rings on the same voxels in every scene; the tiny decoder, which upsamples a 7 × 7 token
  // map, did not learn that fixed pattern in its 200-step budget (test IoU 0.45 against 0.61 for
  // the prior itself).
  bool voxel_prior = false;
  int tokens() const { return token_grid * token_grid; }
};

// §6.1 loss: class-weighted CE over all voxels plus the resampled BCE.
struct OccupancyLossConfig {
  double free_weight = 0.01, occupied_weight = 0.99;
  double free_per_occupied = 2;  // free voxels sampled per occupied one (min(2·occ, free))
};

// §6.2 AgentHead: widths of the hidden layers after the input d (ReLU between layers).
struct AgentHeadConfig {
  std::vector<int> state_hidden = {1536, 1536, 1536, 1536, 768};  // → 7
  std::vector<int> class_hidden = {1536, 1536, 1536, 192};        // → 4
  double x_max = 32;  // x = (tanh + 1) / 2 · x_max
  double y_max = 20;  // y = tanh · y_max
  // Query selection (not in the released code; DETR's two-stage variant, Zhu et al. 2021): the
  // vision pretraining's head (image_object_head.h, kept in the model) scores the newest frame's
  // visual tokens; the agent queries at t start from the top-`agent_tokens` tokens' features
  // (added to their learned bank rows) and predict their centre as that token's proposed centre
  // plus at most reference_offset_m per axis. The future agents keep the released head unless
  // future_selection.
  bool query_selection = false;
  double reference_offset_m = 8;
  // > 0: non-maximum suppression of the proposals at this centre distance (sgdrive.h), so the
  // queries start at distinct proposed agents rather than at several cells of the nearest one.
  double selection_suppression_m = 0;
  // With query selection, the future agent queries too (not in the released code): their bank rows
  // get the same tokens' features, and future query i tracks current query i: its centre lies
  // within reference_offset_m of current query i's predicted centre moved into the future ego
  // frame, by the ego's current velocity times future_horizon_s (the features' future_idx in
  // seconds; the run config checks they agree), and its class logits are current query i's plus
  // its own head's. So an agent that enters the view far from every current query's prediction is
  // out of the future queries' reach.
  bool future_selection = false;
  double future_horizon_s = 1;
};

// §6.2 matching cost and loss.
struct AgentLossConfig {
  double match_class_weight = 10, match_xy_weight = 0.5;
  double no_object_weight = 0.1;  // CE class weights [1, 1, 1, no_object_weight]
  // false (the released code): the matching's class cost is −log softmax over the 3 real classes,
  // blind to how sure a query is that it holds an object. true: over all 4 classes (as DETR, which
  // uses −p), so the query already most confident of an object at the truth's class is matched and
  // each truth keeps its query from step to step.
  bool match_no_object = false;
};

// §6.3: `stages` × [`linears_per_stage` × (Linear d→d, ReLU), LayerNorm], then Linear(d → 2).
struct GoalHeadConfig {
  int stages = 4;
  int linears_per_stage = 4;
  // The output is multiplied by this (metres). 1 is the released code; a larger scale lets a head
  // that starts near 0 reach goals 10–30 m away in a few hundred steps (the tiny preset's 2-core
  // budget) instead of tens of thousands at lr 1e-3.
  double output_scale_m = 1;
};

// §7: L = L_text + occ·(L_occ(t) + L_occ(t+n)) + agent·L_agent(t) + agent_future·L_agent(t+n) + goal·L_goal.
struct LossWeights {
  double text = 1, occ = 1, agent = 0.1, goal = 1;
  // §7 weighs both agent terms 0.1; a config that sets only `agent` sets both.
  double agent_future = 0.1;
};

// §4.2: the released code draws every Linear of the encoder and the heads from N(0, 0.01).
inline constexpr double kReleasedLinearStd = 0.01;

struct WorldModelConfig {
  std::string name;
  int hidden = 1536;  // d: the LLM width (and the projector's output width)
  // The std of the encoder's and heads' Linear weights at initialisation; 0 = torch's default
  // (uniform ±1/√fan_in). 0.01 shrinks each layer's output by 0.01·√d: 0.39 at d = 1536, but 0.16
  // at the tiny preset's 256, where a deep head then barely moves in a few hundred steps.
  double linear_init_std = kReleasedLinearStd;
  QueryCounts queries;
  WorldEncoderConfig encoder;
  MaskConfig mask;
  FusionMode fusion_mode = FusionMode::kConcat;
  OccupancyDecoderConfig occupancy;
  OccupancyLossConfig occupancy_loss;
  AgentHeadConfig agent;
  AgentLossConfig agent_loss;
  GoalHeadConfig goal;
  LossWeights loss_weights;
};

void read_config(ConfigReader& reader, WorldEncoderConfig& config);
void read_config(ConfigReader& reader, MaskConfig& config);
void read_config(ConfigReader& reader, OccupancyDecoderConfig& config);
void read_config(ConfigReader& reader, OccupancyLossConfig& config);
void read_config(ConfigReader& reader, AgentHeadConfig& config);
void read_config(ConfigReader& reader, AgentLossConfig& config);
void read_config(ConfigReader& reader, GoalHeadConfig& config);
void read_config(ConfigReader& reader, LossWeights& config);
// Also checks the sizes fit together (heads divide d, scene tokens = token_grid², ...).
void read_config(ConfigReader& reader, WorldModelConfig& config);

// `name_or_path`: a built-in preset (sgdrive-2b, tiny) or a JSON file.
WorldModelConfig load_world_model_config(const std::string& name_or_path);
std::vector<std::string> builtin_world_model_configs();

// §11 fusion_mode: for each of the planner's `layers` cross-attention layers (first to last), the
// query groups its keys hold. Concat: all five at every layer. Progressive (a), cumulative:
// layers 1–2 scene; 3–4 + agent; 5–6 + goal; 7–8 + both future groups. Dedicated (b): layers 1
// and 6 scene, 2 and 7 agent, 3 goal, 4 and 8 future scene, 5 future agent. (a) and (b) are
// defined for 8 layers only; other counts are an Error.
std::vector<std::vector<QueryGroup>> fusion_key_groups(FusionMode mode, int layers);

}  // namespace sgdrive::world_model
