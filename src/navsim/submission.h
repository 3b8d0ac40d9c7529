// NAVSIM's leaderboard submissions (docs/reference/navsim.md §1): the pickle the devkit's
// run_create_submission_pickle.py writes and run_pdm_score_from_submission.py and the hosted
// leaderboards read, a dict of the team's details and the predictions, laid out per NAVSIM version:
//   v1.1 (the PDMS / navtest leaderboard):  predictions: [{token: Trajectory}]
//   v2 (the EPDMS leaderboards):            first_stage_predictions:  [{token: Trajectory}]
//                                           second_stage_predictions: [{token: Trajectory}]
// (the second stage holds the reactive synthetic scenes of the two-stage splits; sgdrive writes it
// empty). Each Trajectory is NAVSIM's dataclass: float32 poses (N x 3: x, y, heading in the current
// rear-axle frame) and its nuPlan TrajectorySampling (num_poses, time_horizon, interval_length).
#pragma once

#include <map>
#include <string>

#include "scene/scene.h"

namespace sgdrive {

struct SubmissionTeam {
  std::string team_name = "sgdrive", authors, email, institution, country;
};

enum class SubmissionLayout { v1, v2 };

struct Submission {
  SubmissionTeam team;
  SubmissionLayout layout = SubmissionLayout::v2;
  std::map<std::string, Trajectory> first_stage, second_stage;  // v1: first_stage alone
};

// Poses are rounded to float32 as NAVSIM stores them.
std::string submission_pickle(const Submission& submission);

// A submission pickle from any agent (NAVSIM's Python ones included), in either layout (and tag
// v1.0's, whose `predictions` is the dict itself rather than a list of them). A malformed file, a
// trajectory whose poses do not match its sampling, or a non-finite pose is an Error naming the
// file and the token.
Submission read_submission(const std::string& path);

}  // namespace sgdrive
