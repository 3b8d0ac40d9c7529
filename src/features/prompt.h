// The text side of an SGDrive sample (docs/reference/sgdrive.md §2.5, §4.1): the system message, the user turn
// (image placeholders, the trajectory question, the <world>/<dream> query blocks) and the
// assistant's trajectory answer, as plain strings in chat turns. Tokenising and the internvl2_5
// chat template are src/text/'s job; `<image>` expands there to <img> + IMG_CONTEXT × n + </img>.
//
// The wording is ReCogDrive's training template (navsim/planning/script/run_generate_dataset.py in
// LogosRoboticsGroup/SGDrive, reproduced byte for byte because released weights saw exactly
// these bytes), with the multi-frame camera line of sgdrive_features.py and the history items in
// the training form `-t-3: (x, y, ψ) -t-2: …` (§2.5, "fix_stage2").
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "common/config.h"
#include "scene/frame.h"
#include "scene/scene.h"

namespace sgdrive {

// World-query counts per group (§4.1; §11 `occ_tokens`, `agent_tokens`, `goal_tokens`,
// `dream_world`). 0 disables a group; all zero gives ReCogDrive's text-only prompt.
struct QueryCounts {
  int occ = 625, agent = 50, goal = 1;
  bool dream_world = true;  // future scene + agent queries (the <dream> block)
  int world_tokens() const { return occ + agent + goal; }
  int dream_tokens() const { return dream_world ? occ + agent : 0; }
};
void read_config(ConfigReader& reader, QueryCounts& counts);

// Special tokens of the query blocks (§3: added to the tokenizer).
inline constexpr const char* kWorldStart = "<world>";
inline constexpr const char* kWorldToken = "<WORLD TOKEN>";
inline constexpr const char* kWorldEnd = "</world>";
inline constexpr const char* kDreamStart = "<dream>";
inline constexpr const char* kDreamToken = "<DREAM TOKEN>";
inline constexpr const char* kDreamEnd = "</dream>";
inline constexpr const char* kImagePlaceholder = "<image>";

// The template's number format: signed with 2 decimals ("+1.23", "-0.50"), or "0.0" when the value
// rounded to 2 decimals is within ±0.01. A non-finite value is an Error.
std::string format_prompt_number(double value);

// "TURN LEFT", "GO STRAIGHT", "TURN RIGHT", "UNKNOWN" (the bracketed command of the prompt).
std::string command_text(DrivingCommand command);

// §2.5: the ReCogDrive system message (8 cameras and a 2-s history, inaccurate for SGDrive but
// what the weights were trained with), with its leading and trailing newline.
const std::string& system_message();

// The user turn: `num_frames` × <image>, newline, the question over the 4 history poses (in the
// current ego frame, oldest first) and the command, the output requirements, then (when the
// counts are non-zero) "\n<world>" + N × <WORLD TOKEN> + "</world>" and "\n<dream>" + M ×
// <DREAM TOKEN> + "</dream>".
std::string user_prompt(const Trajectory& history, DrivingCommand command, int num_frames, const QueryCounts& counts);

// "Here is the planning trajectory [PT, (x1, y1, ψ1), ..., (xn, yn, ψn)]." in the number format.
std::string trajectory_answer(const Trajectory& future);

// Parses an answer (generated or not) back into poses: exactly one "[PT, " ... "]" holding
// `num_poses` "(x, y, heading)" triples of decimal numbers; any text may come before it, only an
// optional "." and whitespace after it. Failure is a result, not an exception: generated text is
// expected to be malformed sometimes (the paper's Table 3 scores parsed text trajectories).
struct ParsedTrajectory {
  bool ok = false;
  Trajectory trajectory;
  std::string error;        // why parsing failed, with the character offset
  bool incomplete = false;  // failed only because the text ends early: a prefix of a valid answer
};
ParsedTrajectory parse_trajectory_answer(const std::string& text, int num_poses = 8, double interval_s = 0.5);

// Whether `text` is trajectory_answer()'s format so far: its exact words, `num_poses` triples
// whose numbers are format_prompt_number's ("0.0" or a sign, 1–3 digits, "." and 2 digits), then
// "]."; a complete answer counts. What constrained decoding lets the text agent write.
bool is_trajectory_answer_prefix(std::string_view text, int num_poses = 8);

// One chat turn; role is "system", "user" or "assistant" (the template's roles).
struct ChatTurn {
  std::string role;
  std::string content;
};

// System, user and (when `future` is given) assistant turns of the trajectory sample.
std::vector<ChatTurn> trajectory_conversation(const Trajectory& history, DrivingCommand command, int num_frames,
                                              const QueryCounts& counts, const Trajectory* future);

// The user turn without its "\n<world>…</world>" and "\n<dream>…</dream>" blocks: ReCogDrive's
// text-only prompt (§11 use_world_queries = none, and stage 1a).
std::string strip_query_blocks(const std::string& user_prompt);

// A QA pair of the frame as a chat for driving-QA adaptation (docs/reference/sgdrive.md §9.1): InternVL's default
// system message (the general chat the QA data uses, not the trajectory one), the user turn
// `num_frames` × <image>, a newline and the question, and the answer.
std::vector<ChatTurn> qa_conversation(const QAPair& qa, int num_frames);

}  // namespace sgdrive
