// sgdrive tokenize: text <-> token ids with a tokenizer.json or a preset, and the recipe of the
// tiny model's kind of tokenizer (configs/tokenizer/README.md):
//
//   sgdrive tokenize corpus --out corpus.txt --text docs/reference/sgdrive.md
//   sgdrive tokenize train --corpus corpus.txt --vocab-size 2048 --out tokenizer.json
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <iostream>

#include "cli/commands.h"
#include "common/atomic_file.h"
#include "common/config.h"
#include "common/error.h"
#include "features/prompt.h"
#include "text/bpe_trainer.h"
#include "text/chat_template.h"
#include "text/tokenizer.h"
#include "simworld/generate.h"
#include "simworld/preset.h"
#include "simworld/qa.h"
#include "simworld/town.h"

namespace sgdrive::cli {
namespace {

// ---------------------------------------------------------------------------------------------
// The tokenizer corpus: the project's own text. SGDrive's prompt and answer as the model sees them
// (features/prompt.h, docs/reference/sgdrive.md §2.5) with the world's driving QA
// (docs/reference/simworld.md §6), then any text files given (the world's wording alone allows only
// ~600 merges). It only has to give the tiny tokenizer the right words and number shapes.

constexpr int kFuture = 8;  // 8 waypoints at 0.5 s (docs/reference/sgdrive.md §2.6)

// Poses of frames [first, last] in the ego frame of frame `now`.
Trajectory relative_poses(const Log& log, int now, int first, int last) {
  SE2 inverse = log.frames[now].ego.pose.inverse();
  Trajectory out;
  for (int i = first; i <= last; ++i) {
    SE2 p = inverse * log.frames[i].ego.pose;
    out.poses.push_back({p.x, p.y, wrap_angle(p.heading)});
  }
  return out;
}

// One training sample: system, user turn (4 camera blocks, history, command, output rules, one
// world and one dream query token: added tokens are not learned) and answer.
std::string sgdrive_sample(const Log& log, int now) {
  const Trajectory history = relative_poses(log, now, now - Scene::kNumHistoryFrames + 1, now);
  const QueryCounts one_of_each{1, 0, 0, true};
  ChatPrompt prompt;
  prompt.system = system_message();
  prompt.question = user_prompt(history, log.frames[now].command, 4, one_of_each);
  prompt.image_tiles = {1, 1, 1, 1};  // each <image> becomes <img><IMG_CONTEXT></img>
  return build_chat_prompt(prompt, 1) + trajectory_answer(relative_poses(log, now, now + 1, now + kFuture)) +
         "<|im_end|>\n";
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
      if (i >= Scene::kNumHistoryFrames - 1 && i + kFuture < int(log.frames.size())) corpus += sgdrive_sample(log, i);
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
  const auto ids =
      json_to<std::vector<int32_t>>(parse_json(r.text, "--decode TEXT (a JSON array of token ids)"), "--decode", "TEXT");
  fmt::print("{}\n", tokenizer.decode(ids, r.skip_special));
}

struct TrainRequest {
  std::string corpus, out;
  int vocab_size = 2048;
};

void run_train(const TrainRequest& r) {
  require_distinct_outputs({{"--out", r.out}}, {{"--corpus", r.corpus}});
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
    std::vector<NamedPath> inputs;
    for (const std::string& path : *texts) inputs.push_back({"--text", path});
    require_distinct_outputs({{"--out", *corpus_out}}, inputs);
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
