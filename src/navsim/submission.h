// NAVSIM's leaderboard submissions (docs/reference/navsim.md §1): the pickle the devkit's
// run_create_submission_pickle.py writes and run_pdm_score_from_submission.py and the hosted
// leaderboard read, a dict of the team's details and
//   first_stage_predictions:  [{token: Trajectory}]
//   second_stage_predictions: [{token: Trajectory}]  (two-stage splits; empty otherwise)
// with each Trajectory NAVSIM's dataclass: float32 poses (N x 3: x, y, heading in the current
// rear-axle frame) and its nuPlan TrajectorySampling (num_poses, time_horizon, interval_length).
#pragma once

#include <map>
#include <string>

#include "scene/scene.h"

namespace sgdrive {

struct SubmissionTeam {
  std::string team_name = "sgdrive", authors, email, institution, country;
};

struct Submission {
  SubmissionTeam team;
  std::map<std::string, Trajectory> first_stage, second_stage;
};

// Poses are rounded to float32 as NAVSIM stores them.
std::string submission_pickle(const Submission& submission);

// A submission pickle from any agent (NAVSIM's Python ones included). A malformed file, a
// trajectory whose poses do not match its sampling, or a non-finite pose is an Error naming the
// file and the token.
Submission read_submission(const std::string& path);

}  // namespace sgdrive
