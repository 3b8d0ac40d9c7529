// SGDrive stage 1 end to end on a small generated world: the chat's tokens and labels, batches,
// the structured mask through the whole network, that a tiny model over-fits a few scenes, and
// that a run stopped in its vision pretraining and resumed ends where an uninterrupted one does.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "common/atomic_file.h"
#include "common/error.h"
#include "train/checkpoint.h"
#include "train/stage1_run.h"
#include "train/stage1_train.h"
#include "simworld/generate.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
using namespace world_model;

std::vector<int64_t> ids_of(const Tokenizer& t, const std::string& text) {
  const std::vector<int32_t> ids = t.encode(text);
  return {ids.begin(), ids.end()};
}

TEST(TokenizeChat, LabelsAreTheAnswerAndItsImEndOnly) {
  const Tokenizer tok = Tokenizer::preset("tiny");
  const std::vector<ChatTurn> turns{{"system", "Drive."}, {"user", "<image>\nWhere?"}, {"assistant", "Left lane."}};
  const TokenizedChat chat = tokenize_chat(turns, tok, 2, {3});
  const std::string prompt = "<|im_start|>system\nDrive.<|im_end|>\n<|im_start|>user\n<img>" +
                             std::string("<IMG_CONTEXT>") + "<IMG_CONTEXT><IMG_CONTEXT><IMG_CONTEXT><IMG_CONTEXT>" +
                             "<IMG_CONTEXT></img>\nWhere?<|im_end|>\n<|im_start|>assistant\n";
  const std::vector<int64_t> head = ids_of(tok, prompt), answer = ids_of(tok, "Left lane.<|im_end|>");
  std::vector<int64_t> expected = head;
  expected.insert(expected.end(), answer.begin(), answer.end());
  expected.push_back(ids_of(tok, "\n").at(0));
  EXPECT_EQ(chat.ids, expected);
  ASSERT_EQ(chat.labels.size(), chat.ids.size());
  // Position i predicts token i + 1: labelled exactly from the header's last token to the token
  // before <|im_end|>; the final newline is not predicted.
  for (size_t i = 0; i < chat.ids.size(); ++i) {
    const bool labelled = i + 1 >= head.size() && i + 1 < head.size() + answer.size();
    EXPECT_EQ(chat.labels[i], labelled ? chat.ids[i + 1] : kIgnoreLabel) << i;
  }
  EXPECT_EQ(answer.back(), *tok.token_to_id("<|im_end|>"));
}

TEST(TokenizeChat, PromptWithoutAnswerHasNoLabels) {
  const Tokenizer tok = Tokenizer::preset("tiny");
  const TokenizedChat chat = tokenize_chat({{"system", "S"}, {"user", "Q"}}, tok, 4, {});
  EXPECT_EQ(std::count(chat.labels.begin(), chat.labels.end(), kIgnoreLabel), int64_t(chat.ids.size()));
  EXPECT_THROW(tokenize_chat({{"user", "Q"}, {"system", "S"}}, tok, 4, {}), Error);
}

// Two train logs of 12 s with a small camera and a coarse LiDAR; a test log.
class WorldRunTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("sgdrive-world-run-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    data_ = (dir_ / "world.sqlite").string();
    const WorldPreset preset = parse_world_preset(nlohmann::json::parse(R"({
      "name": "world-run-test", "seed": 3,
      "splits": {"train": {"towns": 1, "logs_per_town": 1}, "test": {"towns": 1, "logs_per_town": 1}},
      "simulation": {"duration_s": 12},
      "sensors": {"cameras": [{"name": "cam_f0", "width": 64, "height": 36}], "lidar": {"azimuth_steps": 180}}
    })"),
                                                  "world-run-test.json");
    generate_dataset(preset, data_, 2);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  // The tiny run config with short stages, its vision pretraining on the test's own images.
  static std::string config_json(int steps_1a, int steps_1b) {
    nlohmann::json c = nlohmann::json::parse(world_run_config_text("tiny", where_));
    c["vision_pretraining"]["world"] = "";
    c["vision_pretraining"]["train"].update({{"steps", 20}, {"batch_size", 2}, {"warmup_steps", 2}, {"lr", 5e-3}});
    c["stage1a"]["steps"] = steps_1a;
    c["stage1a"]["warmup_steps"] = 2;
    c["stage1b"]["steps"] = steps_1b;
    c["stage1b"]["warmup_steps"] = 2;
    c["stage1a"]["log_interval"] = c["stage1b"]["log_interval"] = 1;
    return c.dump();
  }
  static WorldTrainOptions options(const std::string& name, const std::string& json, int64_t samples) {
    const std::string path = (dir_ / (name + ".json")).string();
    write_file_atomic(path, json);
    WorldTrainOptions o;
    o.data = data_;
    o.out = (dir_ / name).string();
    o.config = path;
    o.threads = 1;
    o.max_samples = samples;
    return o;
  }
  static fs::path dir_;
  static std::string data_, where_;
};
fs::path WorldRunTest::dir_;
std::string WorldRunTest::data_, WorldRunTest::where_;

std::vector<nlohmann::json> read_log(const fs::path& path) {
  std::vector<nlohmann::json> rows;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) rows.push_back(nlohmann::json::parse(line));
  return rows;
}

TEST_F(WorldRunTest, BatchHoldsPaddedChatsTilesAndTargets) {
  const WorldRunConfig config = parse_world_run_config(config_json(1, 1), "test");
  const std::vector<WorldSample> samples = load_world_samples(Dataset(data_), "train", config.features, 2, 2);
  const Tokenizer tok = Tokenizer::preset("tiny");
  const BatchFormat format = batch_format(config, tok, true);
  const WorldExample a = trajectory_example(samples[0], format), b = qa_example(samples[1], 0, format);
  // A QA chat has no query blocks, so it cannot share a batch with query-holding chats…
  EXPECT_THROW(make_world_batch({&a, &b}, format, true), Error);
  // …but two trajectory chats can.
  const WorldExample c = trajectory_example(samples[1], format);
  const WorldBatch batch = make_world_batch({&a, &c}, format, true);
  const int64_t length = int64_t(std::max(a.chat.ids.size(), c.chat.ids.size()));
  EXPECT_EQ(batch.input_ids.sizes(), (std::vector<int64_t>{2, length}));
  EXPECT_EQ(batch.key_valid.sum().item<int64_t>(), int64_t(a.chat.ids.size() + c.chat.ids.size()));
  EXPECT_EQ(batch.pixel_values.sizes(), (std::vector<int64_t>{8, 3, 224, 224}));  // 4 frames × 1 tile each
  EXPECT_EQ(batch.layouts[0][QueryGroup::kOcc].size(), 49);
  EXPECT_EQ(batch.layouts[1][QueryGroup::kAgentFuture].size(), 16);
  EXPECT_EQ(batch.targets.occ.sizes(), (std::vector<int64_t>{2, 50, 50, 8}));
  EXPECT_EQ(batch.targets.goal[1][0].item<float>(), float(samples[1].goal.x));
  EXPECT_EQ(batch.targets.agent[0].labels.size(0), int64_t(samples[0].agents.size()));
}

// Perturbing one group's query bank rows changes exactly the groups §5.1 lets see it. With two
// layers the future scene also hears of it through the delimiters between the blocks (§5.1
// "delimiter leakage", the released code) unless block_delimiters hides them.
TEST_F(WorldRunTest, StructuredMaskIsolatesQueryGroupsThroughTheWholeNetwork) {
  WorldRunConfig config = parse_world_run_config(config_json(1, 1), "test");
  const std::vector<WorldSample> samples = load_world_samples(Dataset(data_), "train", config.features, 2, 1);
  const Tokenizer tok = Tokenizer::preset("tiny");
  const BatchFormat format = batch_format(config, tok, true);
  const WorldExample e = trajectory_example(samples[0], format);
  const WorldBatch batch = make_world_batch({&e}, format, false);
  torch::NoGradGuard no_grad;
  struct Case {
    MaskMode mode;
    bool block_delimiters;
    bool goal_sees, occ_future_sees;
  };
  for (const Case& c : {Case{MaskMode::kStructured, true, false, false}, Case{MaskMode::kStructured, false, false, true},
                        Case{MaskMode::kCausal, false, true, true}}) {
    config.world_config.mask = {c.mode, c.block_delimiters};
    // Without the encoder's residuals a freshly initialised bank never reaches the LLM (see
    // WorldEncoderConfig::residual), and no perturbation of it could be seen anywhere.
    config.world_config.encoder.residual = true;
    SGDrive model = make_sgdrive(config);
    const SGDriveOutput before = model->forward(batch);
    model->encoder->world_queries.narrow(1, 49, 16).add_(1.0);  // the current-agent rows
    const SGDriveOutput after = model->forward(batch);
    // Blocked keys get finfo.min, whose softmax weight is exactly 0: blocked groups stay bit-identical.
    auto changed = [&](QueryGroup g) { return !torch::equal(before.states[g], after.states[g]); };
    EXPECT_FALSE(changed(QueryGroup::kOcc));  // earlier in the sequence: causal anyway
    EXPECT_TRUE(changed(QueryGroup::kAgent));
    EXPECT_TRUE(changed(QueryGroup::kAgentFuture));  // same category, later in time
    EXPECT_EQ(changed(QueryGroup::kGoal), c.goal_sees);
    EXPECT_EQ(changed(QueryGroup::kOccFuture), c.occ_future_sees);
  }
}

// Inference's forward (the last layer on the query rows alone) gives the full forward's query
// states, for a padded batch of two chats of different lengths.
TEST_F(WorldRunTest, QueryRowsAloneEqualTheFullForwardsQueryStates) {
  const WorldRunConfig config = parse_world_run_config(config_json(1, 1), "test");
  const std::vector<WorldSample> samples = load_world_samples(Dataset(data_), "train", config.features, 2, 2);
  const Tokenizer tok = Tokenizer::preset("tiny");
  const BatchFormat format = batch_format(config, tok, true);
  const WorldExample a = trajectory_example(samples[0], format), b = trajectory_example(samples[1], format);
  const WorldBatch batch = make_world_batch({&a, &b}, format, false);
  ASSERT_FALSE(batch.key_valid.all().item<bool>());  // padded: the samples' query rows differ
  torch::NoGradGuard no_grad;
  SGDrive model = make_sgdrive(config);
  const SGDriveOutput full = model->forward(batch);
  const SGDriveOutput rows = model->forward(batch, nullptr, {}, SGDriveRows::queries);
  EXPECT_FALSE(rows.hidden.defined());
  for (QueryGroup g : kAllQueryGroups) {
    ASSERT_EQ(rows.states[g].defined(), full.states[g].defined()) << int(g);
    if (full.states[g].defined())
      EXPECT_LT((rows.states[g] - full.states[g]).abs().max().item<double>(), 1e-5) << int(g);
  }
  vlm::KvCache cache;
  EXPECT_THROW(model->forward(batch, &cache, {}, SGDriveRows::queries), Error);
  const WorldExample qa = qa_example(samples[1], 0, format);
  EXPECT_THROW(model->forward(make_world_batch({&qa}, format, false), nullptr, {}, SGDriveRows::queries), Error);
}

// The text trajectory's decoding (Table 3): greedy tokens from the KV cache of a structured-mask
// prefill equal those of full recomputation, each token appended to the prompt and the whole
// sequence run again (the answer rows are plain causal, §5.1).
TEST_F(WorldRunTest, AnswerDecodingWithTheCacheEqualsFullRecomputation) {
  const WorldRunConfig config = parse_world_run_config(config_json(1, 1), "test");
  std::vector<WorldSample> samples = load_world_samples(Dataset(data_), "train", config.features, 2, 1);
  samples[0].conversation.resize(2);  // system and user: the prompt ends at the assistant header
  const Tokenizer tok = Tokenizer::preset("tiny");
  const BatchFormat format = batch_format(config, tok, true);
  const WorldExample e = trajectory_example(samples[0], format);
  WorldBatch batch = make_world_batch({&e}, format, false);
  torch::NoGradGuard no_grad;
  SGDrive model = make_sgdrive(config);
  ASSERT_EQ(model->config().mask.mode, MaskMode::kStructured);
  const std::vector<int64_t> tokens = generate_answer(*model, batch, 4, {});
  ASSERT_EQ(tokens.size(), 4u);
  for (int64_t token : tokens) {
    const torch::Tensor hidden = model->forward(batch).hidden;
    EXPECT_EQ(model->vlm->logits(hidden.select(1, hidden.size(1) - 1)).argmax(-1).item<int64_t>(), token);
    batch.input_ids = torch::cat({batch.input_ids, torch::full({1, 1}, token, torch::kLong)}, 1);
    batch.key_valid = torch::cat({batch.key_valid, torch::ones({1, 1}, torch::kBool)}, 1);
  }
  // keep_going ends decoding: here after the second token.
  const WorldBatch prompt = make_world_batch({&e}, format, false);
  const std::vector<int64_t> two_tokens = generate_answer(
      *model, prompt, 4, {}, [](const std::vector<int64_t>& so_far) { return so_far.size() < 2; });
  EXPECT_EQ(two_tokens, std::vector<int64_t>(tokens.begin(), tokens.begin() + 2));
  WorldBatch two = make_world_batch({&e, &e}, format, false);
  EXPECT_THROW(generate_answer(*model, two, 4, {}), Error);
}

TEST_F(WorldRunTest, TinyModelOverfitsAFewScenes) {
  const auto start = std::chrono::steady_clock::now();
  // Two scenes, one frame each, a high learning rate and every head weighted 1 (the released
  // λ = 0.1 for the agents, docs/reference/sgdrive.md §7, would leave them a tenth of the step): every term must
  // fall fast. The future agents untracked: a tracked future query reaches only within 8 m of its
  // current query's prediction, and this world's future agents are partly new ones elsewhere (its
  // future L1 stays at ~13 after falling from 22).
  nlohmann::json c = nlohmann::json::parse(config_json(4, 90));
  c["features"]["num_frames"] = 1;
  const std::string world_model = (dir_ / "overfit-world-model.json").string();
  write_file_atomic(world_model,
                    R"({"base": "tiny", "agent": {"future_selection": false}, "loss_weights": {"agent_future": 1}})");
  c["world_model"] = world_model;
  for (const char* stage : {"stage1a", "stage1b"}) {
    c[stage]["batch_size"] = 2;
    c[stage]["lr"] = 5e-3;
  }
  const WorldTrainReport r = train_world(options("overfit", c.dump(), 2));
  ASSERT_TRUE(r.complete);
  std::cout << "[ overfit  ] stage 1 on 2 scenes: " << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
            << " s, 1a " << r.stage1a.seconds / 4 << " s/step, 1b " << r.stage1b.seconds / 90 << " s/step\n";
  const std::vector<nlohmann::json> log = read_log(dir_ / "overfit" / "stage1b" / "log.jsonl");
  ASSERT_EQ(log.size(), 90u);
  // Means over the first and the last 5 steps (one batch per step is noisy). The occupancy, goal
  // and future-agent terms fall 3.5–30× here; the text (the answer's numbers after 4 QA steps) ~2×
  // and the current agents' set loss ~2.8× only (their boxes start at the proposals of a tower
  // pretrained for 20 steps). Each term must fall by a third, the world heads but the current
  // agents by half.
  auto mean = [&](size_t from, const char* term) {
    double sum = 0;
    for (size_t i = from; i < from + 5; ++i) sum += log[i][term].get<double>();
    return sum / 5;
  };
  for (const char* term : {"text", "occ", "occ_future", "agent", "agent_future", "goal"}) {
    const double first = mean(0, term), last = mean(log.size() - 5, term);
    std::cout << "[ overfit  ] " << term << " " << first << " -> " << last << "\n";
    const bool slow = std::string(term) == "agent" || std::string(term) == "text";
    EXPECT_LT(last, first / (slow ? 1.5 : 2)) << term;
  }
  EXPECT_TRUE(r.evaluation.count("occ_iou"));
  EXPECT_TRUE(r.evaluation.count("baseline_goal_l1_m"));
  // The t+n references are scored on the same future targets as the future head.
  EXPECT_EQ(r.evaluation.at("held_agent_future_targets"), r.evaluation.at("agent_future_targets"));
  EXPECT_EQ(r.evaluation.at("held_truth_agent_future_targets"), r.evaluation.at("agent_future_targets"));
}

TEST_F(WorldRunTest, AResumeAfterAFinishedStageIsExact) {
  // Stopped inside 1a, right after a finished vision pretraining, and resumed: the weights of both
  // stages after 1b equal those of a run that went straight through. (A stage that inherits the
  // previous stage's gradients decays its read-out head where the resumed run does not.)
  nlohmann::json c = nlohmann::json::parse(config_json(4, 2));
  c["vision_pretraining"]["train"].update({{"steps", 2}, {"warmup_steps", 1}});
  ASSERT_TRUE(train_world(options("boundary-full", c.dump(), 2)).complete);
  WorldTrainOptions split = options("boundary-split", c.dump(), 2);
  split.stop_after = 2;
  EXPECT_FALSE(train_world(split).complete);
  EXPECT_TRUE(fs::exists(dir_ / "boundary-split" / "stage1a"));
  split.stop_after = 0;
  split.resume = true;
  ASSERT_TRUE(train_world(split).complete);
  const WorldRun a = load_world_run((dir_ / "boundary-full").string()), b = load_world_run((dir_ / "boundary-split").string());
  const auto pa = a.model->named_parameters(), pb = b.model->named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (const auto& item : pa) EXPECT_TRUE(torch::equal(item.value(), pb[item.key()])) << item.key();
}

TEST_F(WorldRunTest, VisionPretrainingFitsAFewImagesAndResumesExactly) {
  // 30 pretraining steps on 2 images, then 2 + 2 steps of 1a / 1b; a second run is stopped after
  // 15 pretraining steps (as if killed after its checkpoint) and resumed.
  nlohmann::json c = nlohmann::json::parse(config_json(2, 2));
  c["vision_pretraining"]["train"].update({{"steps", 30}, {"log_interval", 1}});
  const WorldTrainReport full = train_world(options("vision-full", c.dump(), 2));
  ASSERT_TRUE(full.complete);
  EXPECT_EQ(full.vision.steps, 30);
  EXPECT_EQ(full.vision.examples, 2);
  const std::vector<nlohmann::json> log = read_log(dir_ / "vision-full" / "vision" / "log.jsonl");
  ASSERT_EQ(log.size(), 30u);
  for (const char* term : {"ce", "l1"}) {
    double first = 0, last = 0;
    for (size_t i = 0; i < 5; ++i) first += log[i][term].get<double>(), last += log[log.size() - 5 + i][term].get<double>();
    std::cout << "[ vision   ] " << term << " " << first / 5 << " -> " << last / 5 << "\n";
    EXPECT_LT(last, first / 2) << term;
  }
  // The cell figures on the test split, also written beside the stage's checkpoints.
  EXPECT_GT(full.vision_evaluation.at("cells"), 0);
  EXPECT_TRUE(fs::exists(dir_ / "vision-full" / "vision" / "eval-test.json"));

  WorldTrainOptions split = options("vision-split", c.dump(), 2);
  split.stop_after = 15;
  const WorldTrainReport first = train_world(split);
  EXPECT_EQ(first.vision.steps, 15);
  EXPECT_FALSE(first.complete);
  EXPECT_FALSE(fs::exists(dir_ / "vision-split" / "stage1a"));
  split.stop_after = 0;
  split.resume = true;
  const WorldTrainReport second = train_world(split);
  ASSERT_TRUE(second.complete);
  EXPECT_EQ(second.vision.start_step, 15);
  const WorldRun a = load_world_run((dir_ / "vision-full").string()), b = load_world_run((dir_ / "vision-split").string());
  const auto pa = a.model->named_parameters(), pb = b.model->named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (const auto& item : pa) EXPECT_TRUE(torch::equal(item.value(), pb[item.key()])) << item.key();
  EXPECT_TRUE(pa.contains("image_objects.linear.weight"));

  // The cells are the visual tokens only with one tile per image.
  c["tiling"]["max_tiles"] = 2;
  EXPECT_THROW(parse_world_run_config(c.dump(), "two-tiles.json"), Error);
}

TEST_F(WorldRunTest, VisionPretrainingGeneratesItsWorldIntoTheRunOnce) {
  // vision_pretraining.world names a world preset (here a file: one 8 s log, another seed): without
  // --vision-data the run generates it into RUN/vision_world.sqlite and pretrains on its train scenes.
  const std::string preset = (dir_ / "vision-world-preset.json").string();
  write_file_atomic(preset, R"({"name": "vision-world", "seed": 9, "splits": {"train": {"towns": 1, "logs_per_town": 1}},
    "simulation": {"duration_s": 8}, "sensors": {"cameras": [{"name": "cam_f0", "width": 64, "height": 36}]}})");
  nlohmann::json c = nlohmann::json::parse(config_json(1, 1));
  c["vision_pretraining"]["world"] = preset;
  c["vision_pretraining"]["train"]["steps"] = 2;
  const WorldTrainReport r = train_world(options("vision-world", c.dump(), 0));
  ASSERT_TRUE(r.complete);
  const fs::path world = dir_ / "vision-world" / "vision_world.sqlite";
  ASSERT_TRUE(fs::exists(world));
  const size_t scenes = Dataset(world.string()).scene_tokens("train").size();
  EXPECT_EQ(r.vision.examples, int64_t(scenes));
  EXPECT_NE(scenes, Dataset(data_).scene_tokens("train").size());  // not the training data's
  // A resumed run that pretrains again finds the world there and does not rewrite it.
  const auto written = fs::last_write_time(world);
  fs::remove_all(dir_ / "vision-world" / "vision");
  fs::remove_all(dir_ / "vision-world" / "stage1a");
  fs::remove_all(dir_ / "vision-world" / "stage1b");
  WorldTrainOptions again = options("vision-world", c.dump(), 0);
  again.resume = true;
  EXPECT_TRUE(train_world(again).complete);
  EXPECT_EQ(fs::last_write_time(world), written);
}

}  // namespace
}  // namespace sgdrive
