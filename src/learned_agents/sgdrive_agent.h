// SGDrive's agents (docs/reference/sgdrive.md §10), torch-free for the CLI and the evaluator: the
// planner of a stage-2 (or stage-3) run on the query states of its stage-1 model, and the stage-1
// model's own text trajectory.
//
//   sgdrive evaluate --agent sgdrive --checkpoint RUN2      →  load_sgdrive_agent(RUN2)
//   sgdrive evaluate --agent sgdrive_text --checkpoint RUN  →  load_sgdrive_text_agent(RUN)
#pragma once

#include <memory>
#include <string>

#include "agents/agent.h"

namespace sgdrive {

// What seeds the planner's initial noise: the scene token (every scene its own draw), or the log
// name (consecutive frames of a log share it, so that EPDMS's two-frame extended comfort does
// not see sampling noise alone as a change of plan).
enum class NoiseSeed { per_scene, per_log };
NoiseSeed parse_noise_seed(const std::string& name);  // "per-scene" | "per-log"

// The agent of a stage-2 run (its world.json names the stage-1 run): per scene the §10 path —
// tiles → ViT → projector → prompt with queries → one prefill → query states → DDIM — with the
// sampling noise seeded as `noise` says, so a scene always gets the same trajectory.
std::unique_ptr<Agent> load_sgdrive_agent(const std::string& planner_run, NoiseSeed noise = NoiseSeed::per_scene);

// How the text agent decodes its answer: `free`, greedy over every token (the paper's setting);
// `constrained`, greedy over the tokens that keep the text in trajectory_answer()'s format
// (features/prompt.h is_trajectory_answer_prefix) — the same answer wherever free decoding writes
// that format, and a parseable one where it would not. Its counters say how often that was.
enum class TextDecoding { free, constrained };
TextDecoding parse_text_decoding(const std::string& name);  // "free" | "constrained"

// The stage-1 model's own text trajectory (the paper's Table 3 setting): per scene the prompt of
// §2.5 with its queries, one prefill, greedy decoding of the answer, and its "[PT, (x, y, ψ), …]"
// parsed. An answer without 8 parseable poses is an Error (the evaluator's row turns invalid).
std::unique_ptr<Agent> load_sgdrive_text_agent(const std::string& world_run,
                                               TextDecoding decoding = TextDecoding::free);

}  // namespace sgdrive
