// sgdrive tokenize: text <-> token ids with a tokenizer.json or a preset, and the reproducible
// recipe of the tiny model's tokenizer (configs/tokenizer/tiny.json):
//
//   sgdrive tokenize corpus --out corpus.txt --text docs/reference/sgdrive.md
//   sgdrive tokenize train --corpus corpus.txt --vocab-size 2048 --out configs/tokenizer/tiny.json
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <iostream>

#include "cli/commands.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "text/bpe_trainer.h"
#include "text/chat_template.h"
#include "text/tokenizer.h"
#include "world/generate.h"
#include "world/preset.h"
#include "world/qa.h"
#include "world/town.h"

namespace sgdrive::cli {
namespace {

// ---------------------------------------------------------------------------------------------
// The tokenizer corpus: the project's own text. A plausible rendering of the SGDrive prompt
// (docs/reference/sgdrive.md §2.5: system message, history lines, command, [PT, ...] answer) with the world's
// driving QA (docs/reference/world.md §6), then any text files given (the world's wording alone allows only ~600
// merges; the SGDrive spec's prose fills the tiny vocabulary). It only has to give the tiny
// tokenizer the right words and number shapes; the model's prompt builder lives with the features.

constexpr int kHistory = 4;  // -t-3 .. -t-0 (docs/reference/sgdrive.md §2.5)
constexpr int kFuture = 8;   // 8 waypoints at 0.5 s (docs/reference/sgdrive.md §2.6)

const char* kSystemMessage =
    "You are a vehicle trajectory prediction model for autonomous driving. Your task is to predict the ego "
    "vehicle's 4-second future trajectory based on the following inputs: multi-view images from 8 cameras, ego "
    "vehicle position states, and discrete navigation commands. The input provides a 2-second history, and your "
    "output should ensure safe trajectory planning. The predicted trajectory is scored with the PDM score, built "
    "from six sub-metrics:\n"
    "- NC (no at-fault collisions): avoid any collision the ego vehicle is responsible for.\n"
    "- DAC (drivable area compliance): keep the vehicle inside the drivable area.\n"
    "- TTC (time to collision): keep a safe time to collision with other road users.\n"
    "- EP (ego progress): make progress along the route.\n"
    "- Comfort: keep acceleration and jerk within comfortable bounds.\n"
    "- DDC (driving direction compliance): do not drive against the traffic direction.\n"
    "PDMS = NC * DAC * (5 * TTC + 5 * EP + 2 * Comfort + 0 * DDC) / 12. The score is computed from a "
    "non-reactive 4-second simulation in which an LQR controller tracks the trajectory and the other actors "
    "replay their logged motion.";

// docs/reference/sgdrive.md §2.5: signed with two decimals ("+1.23"), or "0.0" when |v| <= 0.01.
std::string format_number(double v) { return std::abs(v) <= 0.01 ? "0.0" : fmt::format("{:+.2f}", v); }

std::string format_pose(const SE2& p) {
  return fmt::format("({}, {}, {})", format_number(p.x), format_number(p.y), format_number(p.heading));
}

const char* command_text(DrivingCommand c) {
  switch (c) {
    case DrivingCommand::left: return "TURN LEFT";
    case DrivingCommand::forward: return "GO STRAIGHT";
    case DrivingCommand::right: return "TURN RIGHT";
    default: return "UNKNOWN";
  }
}

// Poses of frames [first, last] in the ego frame of frame `now`.
std::vector<SE2> relative_poses(const Log& log, int now, int first, int last) {
  SE2 inverse = log.frames[now].ego.pose.inverse();
  std::vector<SE2> out;
  for (int i = first; i <= last; ++i) {
    SE2 p = inverse * log.frames[i].ego.pose;
    out.push_back({p.x, p.y, wrap_angle(p.heading)});
  }
  return out;
}

// One training sample: system, user turn (4 camera blocks, history, command, output rules,
// world and dream query blocks; added tokens are not learned, one of each suffices) and answer.
std::string sgdrive_sample(const Log& log, int now) {
  std::string history;
  std::vector<SE2> past = relative_poses(log, now, now - kHistory + 1, now);
  for (int k = 0; k < kHistory; ++k) history += fmt::format(" -t-{}: {}", kHistory - 1 - k, format_pose(past[k]));
  std::string user;
  for (int camera = 0; camera < 4; ++camera) user += image_token_block(1);
  user += fmt::format(
      "\nAs an autonomous driving system, predict the vehicle's trajectory based on:\n"
      "1. Visual perception from the front camera view over the last {} timesteps\n"
      "2. Historical motion context (last {} timesteps):{}\n"
      "3. Active navigation command: [{}]\n"
      "Output requirements:\n"
      "- Predict {} future trajectory points\n"
      "- Each point format: (x:float, y:float, heading:float)\n"
      "- Use [PT, ...] to encapsulate the trajectory\n"
      "- Maintain numerical precision to 2 decimal places\n"
      "<world><WORLD TOKEN></world>\n<dream><DREAM TOKEN></dream>",
      kHistory, kHistory, history, command_text(log.frames[now].command), kFuture);
  std::string answer = "Here is the planning trajectory [PT";
  for (const SE2& p : relative_poses(log, now, now + 1, now + kFuture)) answer += ", " + format_pose(p);
  answer += "].";
  ChatPrompt prompt;
  prompt.system = kSystemMessage;
  prompt.question = user;
  return build_chat_prompt(prompt, 1) + answer + "<|im_end|>\n";
}

// Logs of the world preset (one town each, sensors skipped), every frame's QA and an SGDrive sample
// for every frame with full history and future.
std::string tokenizer_corpus(const std::string& world, int logs) {
  WorldPreset preset = load_world_preset(world);
  std::string corpus;
  for (int l = 0; l < logs; ++l) {
    uint64_t seed = derive_seed(preset.seed, 7000 + l);
    std::shared_ptr<Map> map = generate_town(preset.town, seed, fmt::format("corpus-town-{}", l));
    SimulatedLog simulated = simulate_log(*map, preset.simulation, Rng(derive_seed(seed, 1)));
    Log log;
    for (size_t i = 0; i < simulated.frames.size(); ++i)
      log.frames.push_back(record_frame(simulated.frames[i], make_token(derive_seed(seed, 2 + i)), preset.annotation_range_m));
    for (int i = 0; i < int(log.frames.size()); ++i) {
      for (const QAPair& qa : make_qa(log, i, *map)) corpus += qa.question + "\n" + qa.answer + "\n";
      if (i >= kHistory - 1 && i + kFuture < int(log.frames.size())) corpus += sgdrive_sample(log, i);
    }
  }
  return corpus;
}

// ---------------------------------------------------------------------------------------------

struct TokenizeRequest {
  std::string tokenizer = "tiny";
  std::string text;
  bool decode = false;
  bool skip_special = false;
};

void run_tokenize(const TokenizeRequest& r) {
  Tokenizer tokenizer = Tokenizer::load(r.tokenizer);
  if (!r.decode) {
    fmt::print("[{}]\n", fmt::join(tokenizer.encode(r.text), ", "));
    return;
  }
  std::vector<int32_t> ids;
  try {
    ids = nlohmann::json::parse(r.text).get<std::vector<int32_t>>();
  } catch (const nlohmann::json::exception&) {
    fail("--decode: TEXT must be a JSON array of token ids, got '{}'", r.text);
  }
  fmt::print("{}\n", tokenizer.decode(ids, r.skip_special));
}

struct TrainRequest {
  std::string corpus, out;
  int vocab_size = 2048;
};

void run_train(const TrainRequest& r) {
  BpeTrainerOptions options;
  options.vocab_size = r.vocab_size;
  options.added_tokens = internvl3_added_tokens();
  for (const std::string& t : sgdrive_added_tokens()) options.added_tokens.push_back({t, true});
  Tokenizer tokenizer = train_bpe(read_file(r.corpus), options);
  write_file_atomic(r.out, tokenizer.to_json().dump(1) + "\n");
  fmt::print("{}: {} ids = 256 bytes + {} merges + {} added tokens\n", r.out, tokenizer.vocab_size(),
             tokenizer.merges().size(), tokenizer.added_tokens().size());
}

}  // namespace

void add_tokenize(CLI::App& app) {
  auto request = std::make_shared<TokenizeRequest>();
  CLI::App* cmd = app.add_subcommand("tokenize", "Text -> token ids (a JSON array), or ids -> text with --decode");
  cmd->add_option("--tokenizer", request->tokenizer,
                  "A tokenizer.json file or a preset (" + fmt::format("{}", fmt::join(Tokenizer::preset_names(), ", ")) + ")")
      ->capture_default_str();
  cmd->add_flag("--decode", request->decode, "TEXT is a JSON array of ids; print the decoded string");
  cmd->add_flag("--skip-special", request->skip_special, "With --decode: drop special tokens");
  cmd->add_option("text", request->text, "The text (or, with --decode, the ids)");
  cmd->require_subcommand(0, 1);

  auto train = std::make_shared<TrainRequest>();
  CLI::App* train_cmd = cmd->add_subcommand(
      "train", "Train a byte-level BPE tokenizer (256 bytes + merges + InternVL3's 31 and SGDrive's 6 added tokens)");
  train_cmd->add_option("--corpus", train->corpus, "UTF-8 text file")->required();
  train_cmd->add_option("--vocab-size", train->vocab_size, "Total ids")->check(CLI::Range(293, 1 << 20))->capture_default_str();
  train_cmd->add_option("--out", train->out, "tokenizer.json to write (atomically)")->required();
  train_cmd->callback([train] { run_train(*train); });

  auto corpus_out = std::make_shared<std::string>();
  auto world = std::make_shared<std::string>("tiny");
  auto logs = std::make_shared<int>(3);
  auto texts = std::make_shared<std::vector<std::string>>();
  CLI::App* corpus_cmd = cmd->add_subcommand("corpus", "Write the tiny tokenizer's training text (world QA + SGDrive prompts)");
  corpus_cmd->add_option("--out", *corpus_out, "Text file to write (atomically)")->required();
  corpus_cmd->add_option("--world", *world, "World preset the logs come from")->capture_default_str();
  corpus_cmd->add_option("--logs", *logs, "Simulated logs")->check(CLI::Range(1, 1000))->capture_default_str();
  corpus_cmd->add_option("--text", *texts, "Text files appended to the corpus (repeatable)");
  corpus_cmd->callback([corpus_out, world, logs, texts] {
    std::string corpus = tokenizer_corpus(*world, *logs);
    for (const std::string& path : *texts) corpus += read_file(path) + "\n";
    write_file_atomic(*corpus_out, corpus);
    fmt::print("{}: {} bytes\n", *corpus_out, corpus.size());
  });

  cmd->callback([cmd, request] {
    if (!cmd->get_subcommands().empty()) return;  // train / corpus ran
    require(cmd->count("text") > 0, "tokenize: give the TEXT to encode (or the ids to --decode)");
    run_tokenize(*request);
  });
}

}  // namespace sgdrive::cli
