#include "learned_agents/sgdrive_agent.h"

#include <atomic>
#include <map>

#include "common/error.h"
#include "common/rng.h"
#include "features/prompt.h"
#include "model/planner/sgdrive_planner.h"
#include "model/torch_threads.h"
#include "train/checkpoint.h"
#include "train/planner_run.h"
#include "train/sgdrive_inference.h"
#include "train/stage_runs.h"
#include "train/stage1_run.h"

namespace sgdrive {
namespace {

using world_model::WorldBatch;

class SGDriveAgent : public Agent {
 public:
  SGDriveAgent(WorldRun world, planner::SGDrivePlanner planner, NoiseSeed noise)
      : world_(std::move(world)), planner_(std::move(planner)), noise_(noise) {
    planner_->eval();
  }
  std::string name() const override { return "sgdrive"; }
  SensorRequest sensors() const override { return world_sensors(world_.config.features); }
  Trajectory plan(const AgentInput& input) const override {
    torch::NoGradGuard no_grad;
    const planner::PlannerInputs inputs =
        planner_inputs(world_, agent_world_sample(input, world_.config.features), &frames_);
    at::Generator generator =
        at::detail::createCPUGenerator(hash_string(noise_ == NoiseSeed::per_log ? input.log_name : input.token));
    const torch::Tensor normalized = planner_->sample(inputs, generator).contiguous();
    const float* v = normalized.data_ptr<float>();
    return denormalize_trajectory(std::vector<float>(v, v + normalized.numel()));
  }
  std::map<std::string, double> counters() const override {
    return {{"frames_encoded", double(frames_.encoded())}, {"frames_reused", double(frames_.reused())}};
  }

 private:
  mutable WorldRun world_;
  mutable planner::SGDrivePlanner planner_;
  NoiseSeed noise_;
  mutable FrameEmbeddings frames_;  // streaming: a log's earlier frames are not encoded again
};

// §2.5 / Table 3: the trajectory the stage-1 model writes as its answer, parsed from the text. The
// prompt is the one stage 1b trained on, up to the assistant header; decoding is greedy.
class SGDriveTextAgent : public Agent {
 public:
  SGDriveTextAgent(WorldRun world, TextDecoding decoding) : world_(std::move(world)), decoding_(decoding) {
    const std::optional<int32_t> end = world_.tokenizer.token_to_id("<|im_end|>");
    require(end.has_value(), "the stage-1 tokenizer has no <|im_end|>");
    stop_ids_ = {*end};
    // No answer longer than the widest well-formed one (every number 7 characters wide) can
    // parse, so decoding stops there: an untrained model would otherwise ramble to any limit.
    Trajectory widest;
    widest.poses.assign(8, SE2(-999.99, -999.99, -9.99));  // §2.6: the 8 poses the parser expects
    max_answer_tokens_ = int(world_.tokenizer.encode(trajectory_answer(widest) + "<|im_end|>").size());
  }
  std::string name() const override { return "sgdrive_text"; }
  SensorRequest sensors() const override { return world_sensors(world_.config.features); }
  Trajectory plan(const AgentInput& input) const override {
    torch::NoGradGuard no_grad;
    const WorldSample sample = agent_world_sample(input, world_.config.features);
    const WorldBatch prompt = prompt_batch(world_, {&sample});
    auto text_of = [&](const std::vector<int64_t>& tokens) {
      return world_.tokenizer.decode(std::vector<int32_t>(tokens.begin(), tokens.end()), true);
    };
    // Decoding ends with the first complete answer, or as soon as the text can no longer become one.
    const auto still_open = [&](const std::vector<int64_t>& tokens) {
      const ParsedTrajectory p = parse_trajectory_answer(text_of(tokens));
      return !p.ok && p.incomplete;
    };
    std::vector<int64_t> chosen;  // the constrained decoder's tokens so far
    bool changed = false;
    const vlm::TokenChooser in_format = [&](const torch::Tensor& logits) {
      const torch::Tensor order = logits.argsort(0, /*descending=*/true);
      const int64_t* ranked = order.data_ptr<int64_t>();
      std::vector<int64_t> candidate = chosen;
      candidate.push_back(ranked[0]);
      for (int64_t r = 0; r < order.numel(); ++r) {
        const int64_t token = candidate.back() = ranked[r];
        // Added tokens decode to nothing or to markup: never part of an answer.
        if (token >= world_.tokenizer.base_vocab_size() || !is_trajectory_answer_prefix(text_of(candidate))) continue;
        changed = changed || r > 0;
        forced_tokens_ += r > 0;
        chosen.push_back(token);
        return token;
      }
      fail("scene {}: no token continues the answer '{}' in its format", input.token, text_of(chosen));
    };
    const std::string text = text_of(world_model::generate_answer(
        *world_.model, prompt, max_answer_tokens_, stop_ids_, still_open,
        decoding_ == TextDecoding::constrained ? in_format : vlm::TokenChooser()));
    ++answers_;
    changed_answers_ += changed;
    const ParsedTrajectory parsed = parse_trajectory_answer(text);
    constexpr size_t kShownCharacters = 160;
    require(parsed.ok, "scene {}: the generated answer holds no trajectory ({}): '{}{}'", input.token, parsed.error,
            text.substr(0, kShownCharacters), text.size() > kShownCharacters ? "…" : "");
    return parsed.trajectory;
  }
  std::map<std::string, double> counters() const override {
    if (decoding_ == TextDecoding::free) return {};
    return {{"answers", double(answers_)},
            {"answers_changed_by_the_format", double(changed_answers_)},
            {"tokens_changed_by_the_format", double(forced_tokens_)}};
  }

 private:
  mutable WorldRun world_;
  TextDecoding decoding_;
  std::vector<int64_t> stop_ids_;
  int max_answer_tokens_ = 0;
  mutable std::atomic<int64_t> answers_{0}, changed_answers_{0}, forced_tokens_{0};
};

}  // namespace

NoiseSeed parse_noise_seed(const std::string& name) {
  if (name == "per-scene") return NoiseSeed::per_scene;
  if (name == "per-log") return NoiseSeed::per_log;
  fail("--noise '{}': expected per-scene or per-log", name);
}

std::unique_ptr<Agent> load_sgdrive_agent(const std::string& planner_run, NoiseSeed noise) {
  use_one_intra_op_thread();  // the evaluator plans scenes on parallel threads
  WorldRun world = load_world_run(world_run_of(planner_run));
  const std::string checkpoint = latest_checkpoint(planner_run);
  planner::SGDrivePlanner planner(run_planner_config(checkpoint_config(checkpoint), checkpoint + "/config.json"));
  load_model_weights(checkpoint, *planner);
  return std::make_unique<SGDriveAgent>(std::move(world), std::move(planner), noise);
}

TextDecoding parse_text_decoding(const std::string& name) {
  if (name == "free") return TextDecoding::free;
  if (name == "constrained") return TextDecoding::constrained;
  fail("--text-decoding '{}': expected free or constrained", name);
}

std::unique_ptr<Agent> load_sgdrive_text_agent(const std::string& world_run, TextDecoding decoding) {
  use_one_intra_op_thread();  // the evaluator plans scenes on parallel threads
  return std::make_unique<SGDriveTextAgent>(load_world_run(world_run), decoding);
}

}  // namespace sgdrive
