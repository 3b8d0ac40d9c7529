// The SGDrive agent's inference path on a tiny trained run: the query states, status and history
// it computes from the agent's view of a scene equal those the stage-2 cache holds for the scene
// (two sample builders, one from the data set's scene, one from NAVSIM's AgentInput; the frames
// encoded together or one by one); the diffusion agent is deterministic, finite, 8 poses long, and
// plans the same whether a frame's embedding was reused or computed; the text agent's failure to write a trajectory
// is an Error naming the scene (the evaluator counts it as an invalid row), and constrained decoding
// gives it one in the trained format, counted.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/error.h"
#include "scene/dataset.h"
#include "model/vlm/safetensors.h"
#include "model/vlm/vlm_config.h"
#include "text/hf_tokenizer_files.h"
#include "train/hub_export.h"
#include "train/query_cache.h"
#include "learned_agents/sgdrive_agent.h"
#include "train/stage2_train.h"
#include "train/sgdrive_inference.h"
#include "train/stage1_run.h"
#include "train/stage1_train.h"
#include "simworld/generate.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

class SGDriveInference : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("sgdrive-inference-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    data_ = (dir_ / "world.sqlite").string();
    const WorldPreset preset = parse_world_preset(nlohmann::json::parse(R"({
      "name": "inference-test", "seed": 5,
      "splits": {"train": {"towns": 1, "logs_per_town": 1}, "test": {"towns": 1, "logs_per_town": 1}},
      "simulation": {"duration_s": 16},
      "sensors": {"cameras": [{"name": "cam_f0", "width": 64, "height": 36}]}
    })"),
                                                  "inference-test.json");
    generate_dataset(preset, data_, 2);

    WorldTrainOptions world;
    world.data = data_;
    world.out = world_run();
    world.config = (dir_ / "run.json").string();
    write_file_atomic(world.config, R"({"base": "tiny", "features": {"num_frames": 2},
      "vision_pretraining": {"enabled": false}, "run_stage1a": false,
      "stage1b": {"steps": 2, "batch_size": 2, "warmup_steps": 1, "log_interval": 1}})");
    world.threads = 2;
    world.max_samples = 4;
    train_world(world);

    SGDrivePlannerOptions planner;
    planner.world_run = world_run();
    planner.data = data_;
    planner.out = planner_run();
    planner.config_path = (dir_ / "planner.json").string();
    write_file_atomic(planner.config_path,
                      R"({"planner_preset": "tiny", "train": {"epochs": 1, "batch_size": 4, "warmup_steps": 1}})");
    planner.threads = 2;
    train_sgdrive_planner(planner);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string world_run() { return (dir_ / "world").string(); }
  static std::string planner_run() { return (dir_ / "planner").string(); }
  static fs::path dir_;
  static std::string data_;
};
fs::path SGDriveInference::dir_;
std::string SGDriveInference::data_;

TEST_F(SGDriveInference, AgentQueryStatesEqualTheStage2Cache) {
  const QueryCache cache((fs::path(planner_run()) / "cache-test").string());
  WorldRun world = load_world_run(world_run());
  const Dataset data(data_);
  FrameEmbeddings frames;
  ASSERT_GT(cache.size(), 0);
  for (int64_t i = 0; i < cache.size(); ++i) {
    SCOPED_TRACE(cache.tokens()[size_t(i)]);
    const CachedBatch cached = cache.batch({i});
    const Scene scene = data.scene(cache.tokens()[size_t(i)], world_sensors(world.config.features));
    torch::NoGradGuard no_grad;
    const WorldSample sample = agent_world_sample(agent_input(scene), world.config.features);
    // Encoding all frames at once (as the cache did) and frame by frame through the streaming
    // cache (as the agent does) differ by float rounding only.
    for (FrameEmbeddings* stream : {static_cast<FrameEmbeddings*>(nullptr), &frames}) {
      const planner::PlannerInputs seen = planner_inputs(world, sample, stream);
      // The agent's poses are float32 (AgentInput), the cache's from the data set's doubles: their
      // rows agree to float32 rounding, and the states computed from them as closely.
      EXPECT_TRUE(torch::allclose(seen.status, cached.inputs.status, 1e-6, 1e-6));
      EXPECT_TRUE(torch::allclose(seen.history, cached.inputs.history, 1e-6, 1e-6));
      for (size_t g = 0; g < seen.states.groups.size(); ++g) {
        ASSERT_EQ(seen.states.groups[g].defined(), cached.inputs.states.groups[g].defined()) << g;
        if (!seen.states.groups[g].defined()) continue;
        ASSERT_EQ(seen.states.groups[g].sizes(), cached.inputs.states.groups[g].sizes()) << g;
        const double diff = (seen.states.groups[g] - cached.inputs.states.groups[g]).abs().max().item<double>();
        EXPECT_LT(diff, 1e-4) << "group " << g << (stream ? ", streamed" : "");
      }
    }
  }
}

TEST_F(SGDriveInference, DiffusionAgentIsDeterministicAndFinite) {
  const std::unique_ptr<Agent> agent = load_sgdrive_agent(planner_run());
  const Dataset data(data_);
  const std::vector<std::string> tokens = data.scene_tokens("test");
  ASSERT_GE(tokens.size(), 2u);
  std::vector<Trajectory> plans;
  for (const std::string& token : {tokens[0], tokens[1], tokens[0]}) {
    plans.push_back(plan_scene(*agent, data.scene(token, agent->sensors())));
    ASSERT_EQ(plans.back().poses.size(), 8u);
    for (const SE2& p : plans.back().poses) EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.heading));
  }
  for (size_t k = 0; k < 8; ++k) {
    EXPECT_EQ(plans[0].poses[k].x, plans[2].poses[k].x);
    EXPECT_EQ(plans[0].poses[k].heading, plans[2].poses[k].heading);
  }
  bool differ = false;  // two scenes: two noise draws and two inputs
  for (size_t k = 0; k < 8; ++k) differ = differ || plans[0].poses[k].x != plans[1].poses[k].x;
  EXPECT_TRUE(differ);

  // Streaming: the second scene's earlier frames came from the first one's, bit-equal to a fresh
  // agent's encoding of them.
  EXPECT_GT(agent->counters().at("frames_reused"), 0);
  const Trajectory fresh = plan_scene(*load_sgdrive_agent(planner_run()), data.scene(tokens[1], agent->sensors()));
  for (size_t k = 0; k < 8; ++k) {
    EXPECT_EQ(fresh.poses[k].x, plans[1].poses[k].x);
    EXPECT_EQ(fresh.poses[k].y, plans[1].poses[k].y);
  }

  // Seeded by the log instead: the same scene gets another (but again fixed) draw.
  const std::unique_ptr<Agent> per_log = load_sgdrive_agent(planner_run(), NoiseSeed::per_log);
  const Scene scene = data.scene(tokens[0], per_log->sensors());
  const Trajectory a = plan_scene(*per_log, scene), b = plan_scene(*per_log, scene);
  bool other_draw = false;
  for (size_t k = 0; k < 8; ++k) {
    EXPECT_EQ(a.poses[k].x, b.poses[k].x);
    other_draw = other_draw || a.poses[k].x != plans[0].poses[k].x;
  }
  EXPECT_TRUE(other_draw);
}

TEST_F(SGDriveInference, TextAgentWithoutATrajectoryIsAnErrorNamingTheScene) {
  const std::unique_ptr<Agent> agent = load_sgdrive_text_agent(world_run());
  const Dataset data(data_);
  const std::string token = data.scene_tokens("test").at(0);
  try {
    plan_scene(*agent, data.scene(token, agent->sensors()));
    ADD_FAILURE() << "two training steps wrote a parseable trajectory";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scene " + token + ": the generated answer holds no trajectory"),
              std::string::npos) << e.what();
  }
}

TEST_F(SGDriveInference, ConstrainedTextAgentWritesTheFormatAndCountsIt) {
  const std::unique_ptr<Agent> agent = load_sgdrive_text_agent(world_run(), TextDecoding::constrained);
  const Dataset data(data_);
  const std::vector<std::string> tokens = data.scene_tokens("test");
  for (const std::string& token : tokens) {
    const Trajectory t = plan_scene(*agent, data.scene(token, agent->sensors()));
    EXPECT_EQ(t.poses.size(), 8u);
  }
  const std::map<std::string, double> counters = agent->counters();
  EXPECT_EQ(counters.at("answers"), double(tokens.size()));
  // Two training steps do not teach the format: every answer needed the grammar somewhere.
  EXPECT_EQ(counters.at("answers_changed_by_the_format"), double(tokens.size()));
  EXPECT_GE(counters.at("tokens_changed_by_the_format"), double(tokens.size()));
  EXPECT_TRUE(load_sgdrive_text_agent(world_run())->counters().empty());  // free decoding keeps none
}

// The run as a hub directory in float32 reads back bit for bit: every VLM and world tensor, the
// sizes, the tokenizer; and a run started from it loads every tensor with no vocabulary growth.
TEST_F(SGDriveInference, ExportedRunReadsBackBitExactly) {
  const std::string out = (dir_ / "exported").string();
  export_world_run(world_run(), out, "float32");
  EXPECT_THROW(export_world_run(world_run(), out, "float32"), Error);  // never over an existing folder
  const WorldRun run = load_world_run(world_run());
  const vlm::Checkpoint vlm_weights = vlm::Checkpoint::open(out);
  const vlm::Checkpoint world_weights = vlm::Checkpoint::open(out + "/sgdrive_simworld.safetensors");
  size_t compared = 0;
  for (const auto& item : run.model->named_parameters()) {
    const bool in_vlm = item.key().rfind("vlm.", 0) == 0;
    const torch::Tensor stored = in_vlm ? vlm_weights.read(item.key().substr(4)) : world_weights.read(item.key());
    EXPECT_TRUE(torch::equal(stored, item.value())) << item.key();
    ++compared;
  }
  EXPECT_EQ(compared, vlm_weights.names().size() + world_weights.names().size());
  const vlm::VlmConfig sizes = vlm::read_hf_vlm_config(out);
  EXPECT_EQ(sizes.llm.vocab_size, run.config.vlm_config.llm.vocab_size);
  EXPECT_EQ(sizes.tokens_per_tile(), run.config.vlm_config.tokens_per_tile());
  const ModelTokenizer tokenizer = load_model_tokenizer(out);
  EXPECT_EQ(tokenizer.tokenizer.to_json(), run.tokenizer.to_json());
  EXPECT_EQ(tokenizer.special.eos, "<|im_end|>");

  WorldRunConfig from_hub = run.config;
  from_hub.vlm = from_hub.tokenizer = from_hub.init_weights = out;
  vlm::LoadReport report;
  const world_model::SGDrive model = make_sgdrive(from_hub, &report);
  EXPECT_TRUE(report.grown.empty());
  EXPECT_TRUE(report.unexpected.empty());
  EXPECT_EQ(report.loaded.size(), vlm_weights.names().size());
  for (const auto& item : model->vlm->named_parameters())
    EXPECT_TRUE(torch::equal(item.value(), vlm_weights.read(item.key()))) << item.key();
}

}  // namespace
}  // namespace sgdrive
