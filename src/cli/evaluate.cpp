// sgdrive evaluate: agent × split -> one CSV row per scene with NAVSIM's columns (v1.1 PDMS or
// v2 EPDMS) and the summary (docs/reference/navsim.md §2, §6, §7): the benchmark number is the mean of the
// per-scene scores.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <nlohmann/json.hpp>

#include "agents/simple_agents.h"
#include "agents/trajectory_file_agent.h"
#include "cli/commands.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "metrics/epdms_scorer.h"
#include "metrics/pdm_closed.h"
#include "metrics/scorer.h"
#include "navsim/submission.h"
#include "scene/dataset.h"
#include "train/ego_mlp_agent.h"
#include "train/job.h"
#include "train/sgdrive_agent.h"

namespace sgdrive::cli {
namespace {

// NAVSIM v1.1's score columns, in its order (§7), after token and valid.
const std::vector<std::string> kPdmsColumns = {
    "no_at_fault_collisions", "drivable_area_compliance", "driving_direction_compliance", "ego_progress",
    "time_to_collision_within_bound", "comfort", "score"};

// NAVSIM v2's (PDMResults fields, then the runner's two_frame_extended_comfort and score, §6).
const std::vector<std::string> kEpdmsColumns = {
    "no_at_fault_collisions", "drivable_area_compliance", "driving_direction_compliance", "traffic_light_compliance",
    "ego_progress", "time_to_collision_within_bound", "lane_keeping", "history_comfort",
    "two_frame_extended_comfort", "pdm_score", "score"};

struct SceneRow {
  std::string token;
  bool valid = false;
  std::vector<double> values;        // the metric's columns, empty when not valid; NaN = empty cell
  bool reference_available = false;  // EP normalised against PDM-Closed (else its ≤ 5 m branch)
  std::string error;                 // why the scene is not valid
  // EPDMS: what EC needs once every frame is scored.
  std::string log_name;
  int64_t timestamp_us = 0;
  EpdmsProposal epdms;
};

std::vector<double> pdms_values(const ProposalScore& p) {
  const PdmSubScores& s = p.sub;
  return {s.no_collision,  s.drivable_area,       s.driving_direction, s.ego_progress,
          s.time_to_collision, s.comfort, p.score};
}

std::vector<double> epdms_values(const EpdmsProposal& p) {
  const EpdmsSubScores& s = p.sub;
  return {s.no_collision, s.drivable_area,  s.driving_direction, s.traffic_light,    s.ego_progress, s.time_to_collision,
          s.lane_keeping, s.history_comfort, s.extended_comfort, p.pdm_score, p.score};
}

// One metric's score of `trajectory` for `scene`, into `row`.
void score_scene(const Scene& scene, const MetricCache& cache, const Trajectory& trajectory, bool epdms, SceneRow& row) {
  if (epdms) {
    EpdmsResult result = score_proposals_epdms(cache, {trajectory});
    row.reference_available = result.reference_available;
    row.epdms = std::move(result.proposals.at(0));
    row.log_name = scene.metadata.log_name;
    row.timestamp_us = scene.current().timestamp_us;
  } else {
    const PdmResult result = score_proposals(cache, {trajectory});
    row.values = pdms_values(result.proposals.at(0));
    row.reference_available = result.reference_available;
  }
  row.valid = true;
}

// What a rank planned for a scene, or why it could not: in a distributed evaluation, the plan
// rank 0 scores.
struct PlannedScene {
  std::optional<Trajectory> trajectory;
  std::string error;
};

// One scene, NAVSIM's loop (§2): metric cache -> agent -> score, once per metric (`epdms[m]`: v2,
// else v1.1). The agent plans once when it is not privileged; a privileged one reads each metric's
// cache. A failing agent or scene makes the row invalid (NAVSIM's valid = False) instead of
// stopping the whole evaluation. `given`: the plan a rank made (plans_of_every_rank).

std::vector<SceneRow> evaluate_scene(const Dataset& data, const std::string& token, const Agent& agent,
                                     const std::vector<bool>& epdms, std::optional<Trajectory>& planned,
                                     const PlannedScene* given = nullptr) {
  std::vector<SceneRow> rows(epdms.size());
  for (SceneRow& row : rows) row.token = token;
  std::optional<Scene> scene;
  std::optional<Trajectory> plan;
  try {
    scene = data.scene(token, given ? SensorRequest::none() : agent.sensors());
    if (given) {
      require(given->trajectory.has_value(), "{}", given->error);
      plan = given->trajectory;
    } else if (!agent.privileged()) {
      plan = plan_scene(agent, *scene);
    }
  } catch (const Error& e) {
    for (SceneRow& row : rows) row.error = e.what();
    return rows;
  }
  std::optional<PdmClosedRun> pdm_closed;  // the same for both metrics: planned once
  for (size_t m = 0; m < rows.size(); ++m) try {
      MetricCache cache = build_metric_cache(*scene, epdms[m] ? NavsimVersion::v2 : NavsimVersion::v1);
      if (!pdm_closed) pdm_closed = run_pdm_closed(*scene, cache);
      add_pdm_closed_reference(*pdm_closed, cache);  // the metric cache holds PDM-Closed's trajectory (§8)
      const Trajectory trajectory = plan ? *plan : plan_scene(agent, *scene, cache);
      if (!planned) planned = trajectory;  // a privileged agent's first metric's plan
      score_scene(*scene, cache, trajectory, epdms[m], rows[m]);
    } catch (const Error& e) {
      rows[m].error = e.what();
    }
  return rows;
}

// EC couples consecutive frames of a log (§6), so it is filled in once every scene is scored, in
// an order that does not depend on which thread scored what.
void add_extended_comfort(std::vector<SceneRow>& rows) {
  std::vector<ScoredFrame> frames;
  std::vector<SceneRow*> valid_rows;
  for (SceneRow& r : rows)
    if (r.valid) {
      frames.push_back({r.log_name, r.timestamp_us, &r.epdms.simulated});
      valid_rows.push_back(&r);
    }
  const std::vector<double> ec = extended_comfort_per_frame(frames);
  for (size_t i = 0; i < valid_rows.size(); ++i) {
    set_extended_comfort(valid_rows[i]->epdms, ec[i]);
    valid_rows[i]->values = epdms_values(valid_rows[i]->epdms);
    valid_rows[i]->epdms.simulated.clear();
  }
}

std::string csv(const std::vector<SceneRow>& rows, const std::vector<std::string>& columns) {
  std::string out = "token,valid";
  for (const auto& c : columns) out += "," + c;
  out += ",pdm_reference\n";
  for (const SceneRow& r : rows) {
    out += fmt::format("{},{}", r.token, r.valid ? "True" : "False");
    for (size_t c = 0; c < columns.size(); ++c)
      out += r.valid && !std::isnan(r.values[c]) ? fmt::format(",{}", r.values[c]) : ",";  // pandas writes NaN empty
    out += r.valid ? fmt::format(",{}\n", r.reference_available ? 1 : 0) : ",\n";
  }
  return out;
}

// "results.csv" -> "results.json", beside it.
std::string summary_path(const std::string& csv_path) {
  return std::filesystem::path(csv_path).replace_extension(".json").string();
}

}  // namespace

void add_agent_options(CLI::App& cmd, AgentOptions& options) {
  cmd.add_option("--noise", options.noise,
                 "sgdrive: seed the planner's initial noise per-scene (the scene token) or per-log (the log name: "
                 "consecutive frames share it, so EPDMS's extended comfort does not score sampling noise)")
      ->check(CLI::IsMember({"per-scene", "per-log"}))
      ->capture_default_str();
  cmd.add_option("--text-decoding", options.text_decoding,
                 "sgdrive_text: free (greedy over every token, the paper's setting) or constrained (greedy over the "
                 "tokens that keep the answer in its trained format; counted in the summary)")
      ->check(CLI::IsMember({"free", "constrained"}))
      ->capture_default_str();
}

std::unique_ptr<Agent> make_agent(const std::string& name, const std::string& checkpoint, const AgentOptions& options) {
  require(options.noise == "per-scene" || name == "sgdrive", "--noise: only the sgdrive agent samples");
  require(options.text_decoding == "free" || name == "sgdrive_text", "--text-decoding: only the sgdrive_text agent decodes text");
  if (name == "ego_mlp") {
    require(!checkpoint.empty(), "--agent ego_mlp needs --checkpoint RUN (from `sgdrive train ego-mlp`)");
    return load_ego_mlp_agent(checkpoint);
  }
  if (name == "sgdrive") {
    require(!checkpoint.empty(), "--agent sgdrive needs --checkpoint RUN2 (from `sgdrive train planner`)");
    return load_sgdrive_agent(checkpoint, parse_noise_seed(options.noise));
  }
  if (name == "sgdrive_text") {
    require(!checkpoint.empty(), "--agent sgdrive_text needs --checkpoint RUN (from `sgdrive train world`)");
    return load_sgdrive_text_agent(checkpoint, parse_text_decoding(options.text_decoding));
  }
  require(checkpoint.empty(), "--checkpoint: agent '{}' has no checkpoint", name);
  return make_simple_agent(name);
}

std::string metric_out_path(const std::string& out, const std::string& metric) {
  std::filesystem::path path(out);
  return path.replace_filename(path.stem().string() + "-" + metric + ".csv").string();
}

namespace {

// Where one metric's CSV goes: --out itself, or OUT-<metric>.csv when several metrics are asked.
std::string results_path(const EvaluateRequest& request, const std::string& metric) {
  return request.metrics.size() == 1 ? request.out : metric_out_path(request.out, metric);
}

std::unique_ptr<Agent> evaluated_agent(const EvaluateRequest& request) {
  if (request.agent != "trajectories") {
    require(request.trajectories.empty(), "--trajectories '{}': only with --agent trajectories", request.trajectories);
    return make_agent(request.agent, request.checkpoint, request.agent_options);
  }
  require(!request.trajectories.empty(), "--agent trajectories needs --trajectories FILE (.json or .csv)");
  require(request.checkpoint.empty(), "--checkpoint: agent 'trajectories' has no checkpoint");
  return std::make_unique<TrajectoryFileAgent>(request.trajectories);
}

// Supplied trajectories for scenes outside the split are not an error (a file may cover several
// splits), but a user who mistyped the split should hear of it.
void report_unused_trajectories(const Agent& agent, const std::vector<std::string>& tokens, const std::string& split) {
  const auto* supplied = dynamic_cast<const TrajectoryFileAgent*>(&agent);
  if (!supplied) return;
  const std::set<std::string> in_split(tokens.begin(), tokens.end());
  size_t unused = 0;
  for (const auto& [token, entry] : supplied->entries()) unused += !in_split.count(token);
  if (unused > 0) spdlog::warn("{} of {} supplied trajectories are for scenes outside split '{}'", unused,
                               supplied->entries().size(), split);
}

// A distributed evaluation's plans (train/job.h): each rank plans a contiguous share of the scenes
// (a log's consecutive frames stay together, so the sgdrive agent reuses their images), and rank 0
// gathers every plan and the agent's counters, summed. Rank 0 then scores every scene as a
// one-process run does, so its CSV is the same byte for byte. The other ranks get nothing.
std::optional<std::vector<PlannedScene>> plans_of_every_rank(const Dataset& data, const std::vector<std::string>& tokens,
                                                             const Agent& agent, int threads,
                                                             std::map<std::string, double>& counters) {
  const JobPlace job = job_place();
  const RowRange share = contiguous_share(int64_t(tokens.size()), job.rank, job.size);
  const size_t begin = size_t(share.begin), end = size_t(share.end);
  std::vector<PlannedScene> mine(end - begin);
  spdlog::info("rank {} of {} plans scenes {}..{} of {}", job.rank, job.size, begin + 1, end, tokens.size());
  Progress progress(fmt::format("plan {} (rank {} of {})", agent.name(), job.rank, job.size), mine.size(), "scenes");
  parallel_for(mine.size(), resolve_threads(threads), [&](size_t i) {
    try {
      mine[i].trajectory = plan_scene(agent, data.scene(tokens[begin + i], agent.sensors()));
    } catch (const Error& e) {
      mine[i].error = e.what();
    }
    progress.advance();
  });
  progress.finish();
  nlohmann::json payload = {{"counters", agent.counters()}, {"plans", nlohmann::json::array()}};
  for (const PlannedScene& p : mine) {
    nlohmann::json poses = nullptr;
    if (p.trajectory) {
      poses = nlohmann::json::array();
      for (const SE2& pose : p.trajectory->poses) poses.push_back({pose.x, pose.y, pose.heading});
    }
    payload["plans"].push_back({{"poses", poses}, {"interval_s", p.trajectory ? p.trajectory->interval_s : 0.0},
                                {"error", p.error}});
  }
  const std::vector<std::string> all = gather_on_main("evaluate-plans", payload.dump());
  if (!job.main()) return std::nullopt;
  std::vector<PlannedScene> plans;
  counters.clear();
  for (const std::string& text : all) {
    const nlohmann::json part = nlohmann::json::parse(text);
    for (const auto& [name, value] : part["counters"].items()) counters[name] += value.get<double>();
    for (const nlohmann::json& p : part["plans"]) {
      PlannedScene plan{std::nullopt, p["error"].get<std::string>()};
      if (!p["poses"].is_null()) {
        plan.trajectory = Trajectory{{}, p["interval_s"].get<double>()};
        for (const nlohmann::json& pose : p["poses"]) plan.trajectory->poses.emplace_back(pose[0], pose[1], pose[2]);
      }
      plans.push_back(std::move(plan));
    }
  }
  return plans;
}

// The CSV and the summary (printed and as JSON) of one metric's rows.
void write_results(const EvaluateRequest& request, const std::string& metric, std::vector<SceneRow>& rows,
                   double seconds, const std::map<std::string, double>& agent_counters) {
  const bool epdms = metric == "epdms";
  const std::vector<std::string>& columns = epdms ? kEpdmsColumns : kPdmsColumns;
  if (epdms) add_extended_comfort(rows);

  // Column means skip invalid rows and NaN cells, as NAVSIM's mean(skipna=True).
  std::vector<double> sums(columns.size(), 0);
  std::vector<int> counts(columns.size(), 0);
  int valid = 0, without_reference = 0, failed = 0;
  constexpr int kShownFailures = 3;  // the CSV marks every invalid scene; the log explains a few
  for (const SceneRow& r : rows) {
    if (!r.valid) {
      if (++failed <= kShownFailures) spdlog::warn("scene {} not scored ({}): {}", r.token, metric, r.error);
      continue;
    }
    ++valid;
    without_reference += !r.reference_available;
    for (size_t c = 0; c < sums.size(); ++c)
      if (!std::isnan(r.values[c])) {
        sums[c] += r.values[c];
        ++counts[c];
      }
  }
  if (failed > kShownFailures) spdlog::warn("{} more scenes not scored ({})", failed - kShownFailures, metric);
  // An agent that fails everywhere (a text planner that never writes a trajectory) is a result,
  // not a crash: the means stay empty and the warning says why.
  if (valid == 0)
    spdlog::warn("{}: no scene of split '{}' could be scored with {} (first error: {})", request.data, request.split,
                 metric, rows[0].error);

  const std::string out = results_path(request, metric);
  nlohmann::json summary = {{"data", request.data},   {"split", request.split}, {"agent", request.agent},
                            {"metric", metric}, {"scenes", rows.size()},  {"valid", valid},
                            {"seconds", seconds}};
  fmt::print("\n{} on {} '{}' ({}): {} scenes, {} valid ({:.1f} scenes/s)\n", request.agent, request.data,
             request.split, metric, rows.size(), valid, rows.size() / std::max(seconds, 1e-9));
  for (size_t c = 0; c < sums.size(); ++c) {
    if (counts[c] == 0) {
      summary["mean"][columns[c]] = nullptr;
      fmt::print("  {:<32} -\n", columns[c]);
      continue;
    }
    const double mean = sums[c] / counts[c];
    summary["mean"][columns[c]] = mean;
    fmt::print("  {:<32} {:.4f}\n", columns[c], mean);
  }
  if (without_reference > 0) {
    const std::string warning = fmt::format(
        "{} of {} scenes have no PDM-Closed reference: their EP uses the 'best progress <= 5 m' branch, "
        "so EP and score are not comparable with NAVSIM's", without_reference, valid);
    spdlog::warn("{}", warning);
    summary["warnings"].push_back(warning);
  }
  summary["scenes_without_reference"] = without_reference;
  for (const auto& [name, value] : agent_counters) {
    summary["agent_counters"][name] = value;
    fmt::print("  {:<32} {}\n", name, value);
  }
  write_file_atomic(out, csv(rows, columns));
  write_file_atomic(summary_path(out), summary.dump(2) + "\n");
  fmt::print("wrote {} and {}\n", out, summary_path(out));
}

// NAVSIM's submission pickle of the agent's trajectories (navsim/submission.h); scenes the agent
// could not plan are left out, as NAVSIM's script leaves out tokens whose agent raised.
void write_submission(const EvaluateRequest& request, const std::vector<std::string>& tokens,
                      const std::vector<std::optional<Trajectory>>& plans) {
  Submission submission;
  submission.team = request.team;
  // The layout of the leaderboard the metric belongs to (navsim/submission.h).
  const bool v1 = request.submission_layout.empty()
                      ? request.metrics == std::vector<std::string>{"pdms"}
                      : request.submission_layout == "v1.1";
  submission.layout = v1 ? SubmissionLayout::v1 : SubmissionLayout::v2;
  for (size_t i = 0; i < tokens.size(); ++i)
    if (plans[i]) submission.first_stage[tokens[i]] = *plans[i];
  write_file_atomic(request.submission, submission_pickle(submission));
  fmt::print("wrote {}: {} of {} scenes planned\n", request.submission, submission.first_stage.size(), tokens.size());
}

}  // namespace

void run_evaluate(const EvaluateRequest& request) {
  require(!request.metrics.empty(), "--metric: name at least one of pdms, epdms");
  std::vector<bool> epdms;
  for (const std::string& metric : request.metrics) {
    require(metric == "pdms" || metric == "epdms",
            "--metric '{}': expected 'pdms' (NAVSIM v1.1) or 'epdms' (NAVSIM v2)", metric);
    require(std::count(request.metrics.begin(), request.metrics.end(), metric) == 1, "--metric '{}' is named twice",
            metric);
    epdms.push_back(metric == "epdms");
  }
  require(std::filesystem::path(request.out).extension() == ".csv", "--out '{}': must end in .csv", request.out);
  if (!request.trajectories.empty())  // the user's file is never overwritten by the results
    for (const std::string& metric : request.metrics) {
      const std::string out = results_path(request, metric);
      for (const std::string& written : {out, summary_path(out)}) {
        std::error_code error;
        require(!std::filesystem::equivalent(written, request.trajectories, error),
                "--out '{}' would overwrite --trajectories '{}'", written, request.trajectories);
      }
    }
  const std::unique_ptr<Agent> agent = evaluated_agent(request);
  const Dataset data(request.data);
  const std::vector<std::string> tokens = data.scene_tokens(request.split);
  require(!tokens.empty(), "{}: split '{}' has no scenes", request.data, request.split);
  report_unused_trajectories(*agent, tokens, request.split);

  // In a distributed job the ranks share out the planning of an agent that plans from its inputs;
  // rank 0 scores. A privileged agent (human, PDM-Closed) plans with the metric cache: rank 0 alone.
  const JobPlace job = job_place();
  std::map<std::string, double> counters;
  std::optional<std::vector<PlannedScene>> given;
  if (job.size > 1 && !agent->privileged()) {
    given = plans_of_every_rank(data, tokens, *agent, request.threads, counters);
    if (!given) return;
  }
  if (!job.main()) return;

  std::vector<std::vector<SceneRow>> rows(request.metrics.size(), std::vector<SceneRow>(tokens.size()));
  std::vector<std::optional<Trajectory>> plans(tokens.size());
  Progress progress("evaluate " + request.agent, tokens.size(), "scenes");
  parallel_for(tokens.size(), resolve_threads(request.threads), [&](size_t i) {
    std::vector<SceneRow> scene_rows =
        evaluate_scene(data, tokens[i], *agent, epdms, plans[i], given ? &(*given)[i] : nullptr);
    for (size_t m = 0; m < scene_rows.size(); ++m) rows[m][i] = std::move(scene_rows[m]);
    progress.advance();
  });
  progress.finish();
  if (!given) counters = agent->counters();
  for (size_t m = 0; m < rows.size(); ++m)
    write_results(request, request.metrics[m], rows[m], progress.elapsed_seconds(), counters);
  if (!request.submission.empty()) write_submission(request, tokens, plans);
}

void add_evaluate(CLI::App& app) {
  auto request = std::make_shared<EvaluateRequest>();
  CLI::App* cmd = app.add_subcommand("evaluate", "Score an agent on a split: per-scene CSV with NAVSIM's "
                                                 "columns and a summary JSON beside it");
  cmd->add_option("--data", request->data, "Data set file")->required();
  cmd->add_option("--split", request->split, "Split to evaluate")->capture_default_str();
  cmd->add_option("--agent", request->agent,
                  "human | pdm_closed | constant_velocity | ego_mlp | sgdrive | sgdrive_text (the stage-1 model's "
                  "text trajectory) | trajectories (a file you supply, --trajectories)");
  cmd->add_option("--trajectories", request->trajectories,
                  "With --agent trajectories: 8 poses (x, y, heading; rear axle, current ego frame, 0.5 s apart) "
                  "per scene token, as JSON {\"token\": [[x, y, heading], ...]}, CSV token,pose,x,y,heading (pose "
                  "0-7) or CSV token,x_0,y_0,heading_0,...,heading_7. A scene missing from the file, or with "
                  "non-finite poses or not 8 of them, is scored valid=False with the reason logged. A .pkl is a "
                  "NAVSIM submission pickle (its first-stage predictions)");
  auto from_submission = std::make_shared<std::string>();
  cmd->add_option("--from-submission", *from_submission,
                  "Score a NAVSIM submission pickle (from any agent, Python ones included): short for --agent "
                  "trajectories --trajectories FILE.pkl");
  cmd->add_option("--submission", request->submission,
                  "Also write the agent's trajectories as a NAVSIM leaderboard submission pickle (FILE.pkl)");
  cmd->add_option("--submission-layout", request->submission_layout,
                  "Submission: NAVSIM v1.1's layout ('predictions', the PDMS leaderboard) or v2's "
                  "('first_stage_predictions', EPDMS); default v1.1 when scoring PDMS alone, else v2")
      ->check(CLI::IsMember({"v1.1", "v2"}));
  cmd->add_option("--team-name", request->team.team_name, "Submission: team name")->capture_default_str();
  cmd->add_option("--authors", request->team.authors, "Submission: the team members");
  cmd->add_option("--email", request->team.email, "Submission: the corresponding member's email");
  cmd->add_option("--institution", request->team.institution, "Submission: affiliation");
  cmd->add_option("--country", request->team.country, "Submission: country or region");
  cmd->add_option("--checkpoint", request->checkpoint, "Run folder of a learned agent (ego_mlp: its run; sgdrive: the planner run; sgdrive_text: the stage-1 run)");
  add_agent_options(*cmd, request->agent_options);
  cmd->add_option("--metric", request->metrics,
                  "pdms (NAVSIM v1.1) | epdms (NAVSIM v2) | pdms,epdms (the agent plans once, both are scored)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--out", request->out,
                  "Per-scene CSV (the summary goes to the .json beside it); with two metrics, OUT-pdms.csv and "
                  "OUT-epdms.csv")
      ->required();
  cmd->add_option("--threads", request->threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->callback([request, from_submission] {
    if (!from_submission->empty()) {
      require(request->agent.empty() || request->agent == "trajectories",
              "--from-submission scores the pickle's trajectories: leave out --agent '{}'", request->agent);
      require(request->trajectories.empty(), "--from-submission and --trajectories both name a file");
      request->agent = "trajectories";
      request->trajectories = *from_submission;
    }
    require(!request->agent.empty(), "--agent is required (or --from-submission FILE.pkl)");
    run_evaluate(*request);
  });
}

}  // namespace sgdrive::cli
