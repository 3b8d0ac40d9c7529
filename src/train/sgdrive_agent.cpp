#include "train/sgdrive_agent.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <set>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "common/rng.h"
#include "features/prompt.h"
#include "model/planner/sgdrive_planner.h"
#include "model/torch_threads.h"
#include "train/checkpoint.h"
#include "train/process_group.h"
#include "train/query_cache.h"
#include "train/sgdrive_inference.h"
#include "train/stage_runs.h"
#include "train/stage1_run.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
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

namespace {

// The query states of `tokens`, in order, into `writer`: chunks of 32 scenes, so that memory holds
// one chunk's images and LiDAR grids, on parallel threads.
void compute_query_states(WorldRun& world, const Dataset& dataset, const std::vector<std::string>& tokens,
                          QueryCacheWriter& writer, int threads, const std::string& label) {
  const size_t chunk = 32;
  Progress progress(label, tokens.size(), "scenes");
  for (size_t begin = 0; begin < tokens.size(); begin += chunk) {
    const size_t end = std::min(tokens.size(), begin + chunk);
    std::vector<WorldSample> samples(end - begin);
    std::vector<planner::PlannerInputs> inputs(samples.size());
    parallel_for(samples.size(), resolve_threads(threads), [&](size_t i) {
      torch::NoGradGuard no_grad;  // per thread: grad mode is thread-local
      const std::string& token = tokens[begin + i];
      samples[i] = build_world_sample(load_world_sample_scene(dataset, token, world.config.features), world.config.features);
      inputs[i] = planner_inputs(world, samples[i]);
      progress.advance();
    });
    for (size_t i = 0; i < samples.size(); ++i) {
      const WorldSample& s = samples[i];
      writer.add(s.token, inputs[i].states, inputs[i].status[0], inputs[i].history[0],
                 torch::tensor(s.future_normalized).reshape({-1, 3}));
    }
  }
  writer.finish();
  progress.finish();
}

// In a distributed job: each rank computes a contiguous share of the scenes not cached yet into a
// cache of its own (out/rank-R, resumable like any cache); rank 0 then copies them into `out` in
// the split's order, which makes the very shards one process writes, and removes the rank caches.
void cache_on_every_rank(ProcessGroup& group, WorldRun& world, const Dataset& dataset,
                         const std::vector<std::string>& todo, const std::string& out, int threads,
                         const QueryCacheOptions& options, const std::string& label) {
  auto share = [&](int rank) {
    const RowRange r = contiguous_share(int64_t(todo.size()), rank, group.size());
    return std::pair<size_t, size_t>{size_t(r.begin), size_t(r.end)};
  };
  auto rank_dir = [&](int rank) { return (fs::path(out) / fmt::format("rank-{}", rank)).string(); };
  const auto [begin, end] = share(group.rank());
  spdlog::info("rank {} of {} caches scenes {}..{} of the {} to cache", group.rank(), group.size(), begin + 1, end,
               todo.size());
  if (end > begin) {
    QueryCacheWriter mine(rank_dir(group.rank()), options);
    std::vector<std::string> mine_todo;
    for (size_t i = begin; i < end; ++i)
      if (!mine.contains(todo[i])) mine_todo.push_back(todo[i]);
    compute_query_states(world, dataset, mine_todo, mine, threads,
                         fmt::format("{} (rank {} of {})", label, group.rank(), group.size()));
  }
  group.barrier(std::chrono::hours(24));  // a large split takes long; a failed rank still ends the wait
  if (group.main()) {
    QueryCacheWriter writer(out, options);
    for (int rank = 0; rank < group.size(); ++rank) {
      const auto [first, last] = share(rank);
      if (last == first) continue;
      const QueryCache part(rank_dir(rank));
      std::map<std::string, int64_t> row;
      for (size_t i = 0; i < part.tokens().size(); ++i) row[part.tokens()[i]] = int64_t(i);
      for (size_t i = first; i < last; ++i) {
        const auto found = row.find(todo[i]);
        require(found != row.end(), "{}: scene {} is missing", rank_dir(rank), todo[i]);
        const CachedBatch b = part.batch({found->second});
        writer.add(todo[i], b.inputs.states, b.inputs.status[0], b.inputs.history[0], b.future[0]);
      }
    }
    writer.finish();
    for (int rank = 0; rank < group.size(); ++rank) fs::remove_all(rank_dir(rank));
  }
  group.barrier(std::chrono::hours(1));  // no rank reads `out` before it is whole
}

}  // namespace

CacheReport cache_query_states(const std::string& world_run, const std::string& data, const std::string& split,
                               const std::string& out, int threads, bool fp16) {
  const auto start = std::chrono::steady_clock::now();
  // Scenes run on parallel threads, as the evaluator plans them (twice the throughput of batches),
  // and one at a time, as the agent sees them: no padding, the very states of inference.
  use_one_intra_op_thread();
  ProcessGroup& group = ProcessGroup::world();
  WorldRun world = load_world_run(world_run);
  const Dataset dataset(data);
  const QueryCacheOptions options{fp16, 256};
  CacheReport report;
  std::vector<std::string> todo;  // the scenes not cached yet
  if (group.size() == 1) {
    QueryCacheWriter writer(out, options);
    for (const std::string& token : dataset.scene_tokens(split))
      if (!writer.contains(token)) todo.push_back(token);
    compute_query_states(world, dataset, todo, writer, threads, "cache " + split);
    report.scenes = writer.size();
  } else {
    // Only rank 0 writes `out`, and only after every rank has read which scenes it holds.
    std::set<std::string> cached;
    if (fs::exists(fs::path(out) / "index.json")) {
      const QueryCache existing(out);
      cached.insert(existing.tokens().begin(), existing.tokens().end());
    }
    for (const std::string& token : dataset.scene_tokens(split))
      if (!cached.count(token)) todo.push_back(token);
    cache_on_every_rank(group, world, dataset, todo, out, threads, options, "cache " + split);
    report.scenes = int64_t(cached.size() + todo.size());
  }
  report.computed = int64_t(todo.size());
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

SGDrivePlannerReport train_sgdrive_planner(const SGDrivePlannerOptions& options) {
  // In a distributed job rank 0 links the world run first; every rank then computes its share of the caches.
  ProcessGroup& group = ProcessGroup::world();
  SGDrivePlannerReport report;
  const std::string train_cache = (fs::path(options.out) / ("cache-" + options.split)).string();
  std::string eval_cache;
  const std::vector<std::string> splits = Dataset(options.data).splits();
  if (!options.eval_split.empty() && std::find(splits.begin(), splits.end(), options.eval_split) != splits.end())
    eval_cache = (fs::path(options.out) / ("cache-" + options.eval_split)).string();
  std::string config_path;
  group.main_first([&] {
    link_world_run(options.out, options.world_run);
    config_path = stage_config_path(options.config_path, options.out, options.world_run, "stage2", /*optional=*/false);
  });
  // Every rank computes a share of the scenes (cache_query_states).
  report.train_cache =
      cache_query_states(options.world_run, options.data, options.split, train_cache, options.threads, options.fp16);
  if (!eval_cache.empty())
    report.eval_cache = cache_query_states(options.world_run, options.data, options.eval_split, eval_cache,
                                           options.threads, options.fp16);
  PlannerTrainOptions train;
  train.cache = train_cache;
  train.eval_cache = eval_cache;
  train.out = options.out;
  train.config_path = config_path;
  train.resume = options.resume && has_checkpoint(options.out);  // a run killed while caching starts fresh
  train.stop_after = options.stop_after;
  train.shard_optimizer = options.shard_optimizer;
  report.planner = train_planner(train);
  return report;
}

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
