// sgdrive evaluate: the flags of evaluation/evaluate.h (an agent on a split, one CSV row per scene
// with NAVSIM's columns and the summary beside it), and the agent options evaluate and plan share.
#include "cli/commands.h"
#include "common/error.h"
#include "evaluation/evaluate.h"

namespace sgdrive::cli {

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
  cmd->add_flag("--allow-invalid", request->allow_invalid,
               "Write the results even when some scenes could not be scored (they are marked valid = False); "
               "without it that is an error and nothing is written");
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
