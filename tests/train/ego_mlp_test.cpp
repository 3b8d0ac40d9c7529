// The ego-status MLP end to end on a small generated world: its features, that it fits, that a
// stopped and resumed run is bit-identical to an uninterrupted one, that damaged checkpoints give
// errors naming the file, and that the trained agent plans.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "common/atomic_file.h"
#include "common/error.h"
#include "model/vlm/safetensors.h"
#include "train/checkpoint.h"
#include "learned_agents/ego_mlp_agent.h"
#include "train/ego_mlp_train.h"
#include "simworld/generate.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

TEST(EgoStatusFeatures, AreTheCurrentFramesVelocityAccelerationAndCommand) {
  AgentInput input;
  input.ego[0] = {SE2(-5, 0, 0), {9, 9}, {9, 9}, one_hot(DrivingCommand::left)};  // history: ignored
  input.ego[3] = {SE2(), {3, 0.5}, {0.2, -0.1}, one_hot(DrivingCommand::right)};
  const std::array<float, 8> f = ego_status_features(input);
  const std::array<float, 8> expected{3, 0.5f, 0.2f, -0.1f, 0, 0, 1, 0};
  EXPECT_EQ(f, expected);
}

std::vector<nlohmann::json> read_log(const std::string& run) {
  std::vector<nlohmann::json> rows;
  std::ifstream in(run + "/log.jsonl");
  for (std::string line; std::getline(in, line);) rows.push_back(nlohmann::json::parse(line));
  return rows;
}

std::string expect_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

// One train log of 30 s (≈ 47 scenes) and one test log, no sensors: the MLP needs none.
class EgoMlpWorld : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("sgdrive-train-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    data_ = (dir_ / "world.sqlite").string();
    const WorldPreset preset = parse_world_preset(nlohmann::json::parse(R"({
      "name": "train-test", "seed": 11,
      "splits": {"train": {"towns": 1, "logs_per_town": 1}, "test": {"towns": 1, "logs_per_town": 1}},
      "simulation": {"duration_s": 30},
      "sensors": {"cameras": [], "lidar": false}
    })"),
                                                  "train-test.json");
    generate_dataset(preset, data_, 2);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  // A run of `train` JSON in RUN = dir_/name.
  static EgoMlpTrainOptions options(const std::string& name, const std::string& train_json) {
    EgoMlpTrainOptions o;
    o.data = data_;
    o.out = (dir_ / name).string();
    o.config_path = (dir_ / (name + ".json")).string();
    write_file_atomic(o.config_path, R"({"train": )" + train_json + "}\n");
    o.threads = 2;
    return o;
  }

  static fs::path dir_;
  static std::string data_;
};
fs::path EgoMlpWorld::dir_;
std::string EgoMlpWorld::data_;

TEST_F(EgoMlpWorld, FitsTheTrainSplit) {
  const EgoMlpTrainReport r =
      train_ego_mlp(options("fit", R"({"steps": 300, "batch_size": 16, "lr": 0.001, "log_interval": 1, "eval_interval": 100})"));
  EXPECT_GE(r.samples, 30);
  EXPECT_EQ(r.steps, 300);
  std::vector<nlohmann::json> log, evals;
  for (const nlohmann::json& row : read_log((dir_ / "fit").string())) (row.contains("eval") ? evals : log).push_back(row);
  ASSERT_EQ(log.size(), 300u);
  ASSERT_EQ(evals.size(), 3u);  // steps 100, 200, 300 on the test split
  EXPECT_EQ(evals[2]["step"], 300);
  EXPECT_DOUBLE_EQ(evals[2]["eval"]["test_l1"].get<double>(), r.eval_loss);
  double last = 0;
  for (size_t i = log.size() - 20; i < log.size(); ++i) last += log[i]["loss"].get<double>() / 20;
  const double first = log[0]["loss"].get<double>();
  EXPECT_GT(first, 1.0);  // metres: the untrained net predicts ≈ 0
  EXPECT_LT(last, first / 8) << "first " << first << " last " << last;
  EXPECT_LT(r.eval_loss, first / 2);  // held out (another town): still far better than untrained
  EXPECT_EQ(log[0]["step"], 1);
  EXPECT_DOUBLE_EQ(log[0]["lr"].get<double>(), 0.001);
  EXPECT_GT(log[0]["grad_norm"].get<double>(), 0);

  // The agent of the run plans 8 finite poses at 0.5 s for every scene of both splits.
  const std::unique_ptr<Agent> agent = load_ego_mlp_agent((dir_ / "fit").string());
  EXPECT_FALSE(agent->privileged());
  const Dataset data(data_);
  for (const std::string& token : data.scene_tokens("train")) {
    const Scene scene = data.scene(token);
    const Trajectory t = plan_scene(*agent, scene);
    ASSERT_EQ(t.poses.size(), 8u);
    EXPECT_DOUBLE_EQ(t.interval_s, 0.5);
    for (const SE2& p : t.poses) EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.heading));
  }
  for (const std::string& token : data.scene_tokens("test")) {
    const Trajectory t = plan_scene(*agent, data.scene(token));
    ASSERT_EQ(t.poses.size(), 8u);
    for (const SE2& p : t.poses) EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.heading));
  }
}

// Warm-up, cosine, clipping and accumulation all on, so every piece of state must survive.
constexpr const char* kResumeConfig = R"({"steps": 20, "batch_size": 8, "grad_accumulation": 2, "lr": 0.001,
    "min_lr": 0.0001, "warmup_steps": 4, "grad_clip_norm": 5.0, "weight_decay": 0.01, "seed": 3,
    "checkpoint_interval": 4, "schedule": "cosine", "log_interval": 1})";

void expect_same_tensors(const std::string& a, const std::string& b) {
  const vlm::SafetensorsFile fa(a), fb(b);
  ASSERT_EQ(fa.entries().size(), fb.entries().size());
  ASSERT_FALSE(fa.entries().empty());
  for (const auto& [name, entry] : fa.entries())
    EXPECT_TRUE(torch::equal(fa.read(name), fb.read(name))) << a << " " << name;
  EXPECT_EQ(fa.metadata(), fb.metadata());
}

TEST_F(EgoMlpWorld, ResumedRunIsBitIdenticalToAnUninterruptedOne) {
  const EgoMlpTrainReport whole = train_ego_mlp(options("whole", kResumeConfig));
  EXPECT_EQ(whole.steps, 20);

  EgoMlpTrainOptions split = options("split", kResumeConfig);
  split.stop_after = 10;  // stops with a checkpoint at step 10, like a run killed right after saving it
  EXPECT_EQ(train_ego_mlp(split).steps, 10);
  split.stop_after = 0;
  split.resume = true;
  split.config_path.clear();  // the run's own config.json
  // Rows the resume drops: one without a step, one a killed writer cut.
  std::ofstream(fs::path(split.out) / "log.jsonl", std::ios::app) << "{}\n{\"step\": 3, \"lo";
  const EgoMlpTrainReport resumed = train_ego_mlp(split);
  EXPECT_EQ(resumed.start_step, 10);
  EXPECT_EQ(resumed.steps, 20);
  EXPECT_EQ(resumed.final_loss, whole.final_loss);

  const std::string a = latest_checkpoint((dir_ / "whole").string()), b = latest_checkpoint(split.out);
  EXPECT_EQ(fs::path(a).filename().string(), "step-00000020");
  expect_same_tensors(a + "/model.safetensors", b + "/model.safetensors");
  expect_same_tensors(a + "/optimizer.safetensors", b + "/optimizer.safetensors");
  EXPECT_TRUE(vlm::SafetensorsFile(a + "/optimizer.safetensors").entries().count("optimizer.mlp.0.weight.exp_avg"));

  // The log reads as one run: 20 rows with the same losses.
  const std::vector<nlohmann::json> la = read_log((dir_ / "whole").string()), lb = read_log(split.out);
  ASSERT_EQ(la.size(), 20u);
  ASSERT_EQ(lb.size(), 20u);
  for (size_t i = 0; i < la.size(); ++i) {
    EXPECT_EQ(la[i]["step"], lb[i]["step"]);
    EXPECT_EQ(la[i]["loss"], lb[i]["loss"]) << i;
    EXPECT_EQ(la[i]["lr"], lb[i]["lr"]) << i;
  }
  // Only the newest checkpoint is kept.
  int folders = 0;
  for (const auto& e : fs::directory_iterator(split.out)) folders += e.is_directory();
  EXPECT_EQ(folders, 1);

  // A fresh run never overwrites a run, and a resumed one must keep its configuration.
  EXPECT_NE(expect_error([&] { train_ego_mlp(options("whole", kResumeConfig)); }).find("--resume"), std::string::npos);
  EgoMlpTrainOptions changed = options("whole", R"({"steps": 30})");
  changed.resume = true;
  EXPECT_NE(expect_error([&] { train_ego_mlp(changed); }).find("configuration differs"), std::string::npos);
}

// A resume may change when the run logs and saves, nothing that decides what it computes; it
// clears what killed saves left; and a run killed before its first checkpoint starts again.
TEST_F(EgoMlpWorld, ResumeKeepsWhatTheRunComputesAndRecoversFromKillsBeforeAnyCheckpoint) {
  const EgoMlpTrainReport whole = train_ego_mlp(options("cadence-whole", kResumeConfig));
  EgoMlpTrainOptions split = options("cadence", kResumeConfig);
  split.stop_after = 6;
  train_ego_mlp(split);
  split.stop_after = 0;
  split.resume = true;
  nlohmann::json config = nlohmann::json::parse(kResumeConfig);
  config["lr"] = 0.002;
  config["batch_size"] = 4;
  split.config_path = options("cadence", config.dump()).config_path;
  EXPECT_EQ(expect_error([&] { train_ego_mlp(split); }),
            split.out + ": the configuration differs from the run's in train.batch_size, train.lr; resume with the "
                        "run's own (only log_interval, checkpoint_interval, checkpoint_minutes may change)");
  config = nlohmann::json::parse(kResumeConfig);
  config["checkpoint_interval"] = 5;
  config["log_interval"] = 2;
  split.config_path = options("cadence", config.dump()).config_path;
  const fs::path stale = fs::path(split.out) / ".step-00000003.tmp-99999";  // a save killed midway
  fs::create_directories(stale);
  const EgoMlpTrainReport resumed = train_ego_mlp(split);
  EXPECT_EQ(resumed.start_step, 6);
  EXPECT_EQ(resumed.final_loss, whole.final_loss);
  expect_same_tensors(latest_checkpoint(split.out) + "/model.safetensors",
                      latest_checkpoint((dir_ / "cadence-whole").string()) + "/model.safetensors");
  EXPECT_FALSE(fs::exists(stale));

  // Killed before its first checkpoint: the folder holds the run's config.json and a log, no
  // 'latest'. --resume, without --config, starts it again from that config.
  EgoMlpTrainOptions early = options("early", kResumeConfig);
  early.stop_after = 1;
  train_ego_mlp(early);
  for (const char* name : {"latest", "step-00000001"}) fs::remove_all(fs::path(early.out) / name);
  early.stop_after = 0;
  early.resume = true;
  early.config_path.clear();
  const EgoMlpTrainReport restarted = train_ego_mlp(early);
  EXPECT_EQ(restarted.start_step, 0);
  EXPECT_EQ(restarted.final_loss, whole.final_loss);
  EXPECT_EQ(read_log(early.out).size(), 20u);

  // One writer at a time: a second lock on the run is refused, naming it, until the first is gone.
  {
    const RunLock held(early.out);
    EXPECT_EQ(expect_error([&] { RunLock second(early.out); }),
              early.out + ": another process is training this run; wait for it, or stop it, before resuming");
    early.config_path.clear();
    EXPECT_NE(expect_error([&] { train_ego_mlp(early); }).find("another process"), std::string::npos);
  }
  EXPECT_NO_THROW(RunLock again(early.out));
}

TEST_F(EgoMlpWorld, DamagedCheckpointsAreErrorsNamingTheFile) {
  const EgoMlpTrainOptions base = options("base", R"({"steps": 3, "batch_size": 8})");
  train_ego_mlp(base);
  const std::string checkpoint_name = fs::path(latest_checkpoint(base.out)).filename().string();
  // A killed writer's temp folder beside a good checkpoint changes nothing.
  fs::create_directories(fs::path(base.out) / ".step-00000009.tmp-1");
  EXPECT_NO_THROW(load_ego_mlp_agent(base.out));

  auto damaged = [&](const std::string& name, const std::function<void(const fs::path&)>& damage) {
    const fs::path copy = dir_ / ("damaged-" + name);
    fs::remove_all(copy);
    fs::copy(base.out, copy, fs::copy_options::recursive);
    damage(copy / checkpoint_name);
    EgoMlpTrainOptions o = base;
    o.out = copy.string();
    o.resume = true;
    o.config_path.clear();
    return expect_error([&] { train_ego_mlp(o); });
  };
  auto truncate = [](const fs::path& file) { fs::resize_file(file, fs::file_size(file) / 2); };
  EXPECT_NE(damaged("opt", [](const fs::path& d) { fs::remove(d / "optimizer.safetensors"); })
                .find("missing optimizer.safetensors"),
            std::string::npos);
  EXPECT_NE(damaged("model", [&](const fs::path& d) { truncate(d / "model.safetensors"); }).find("model.safetensors"),
            std::string::npos);
  EXPECT_NE(damaged("optbad", [&](const fs::path& d) { truncate(d / "optimizer.safetensors"); })
                .find("optimizer.safetensors"),
            std::string::npos);
  EXPECT_NE(damaged("state", [](const fs::path& d) { write_file_atomic((d / "state.json").string(), "{\"step\": "); })
                .find("state.json"),
            std::string::npos);
  EXPECT_NE(damaged("config", [](const fs::path& d) { write_file_atomic((d / "config.json").string(), "{\"trian\": {}}"); })
                .find("trian"),
            std::string::npos);
  EXPECT_NE(damaged("latest", [](const fs::path& d) { fs::remove_all(d); }).find("latest"), std::string::npos);
  // A state no run of this config reaches: a step past its end, samples that are not its steps'.
  const auto with_state = [](const char* field, int64_t value) {
    return [=](const fs::path& d) {
      nlohmann::json state = nlohmann::json::parse(read_file((d / "state.json").string()));
      state[field] = value;
      write_file_atomic((d / "state.json").string(), state.dump());
    };
  };
  EXPECT_NE(damaged("far", with_state("step", 1000000000000000)).find("field 'step' = 1000000000000000 is beyond the run's 3 steps"),
            std::string::npos);
  EXPECT_NE(damaged("samples", with_state("samples_seen", 5)).find("field 'samples_seen' = 5 is not step 3"),
            std::string::npos);
  EXPECT_NE(expect_error([&] { load_ego_mlp_agent((dir_ / "no-such-run").string()); }).find("no-such-run"),
            std::string::npos);
}

}  // namespace
}  // namespace sgdrive
