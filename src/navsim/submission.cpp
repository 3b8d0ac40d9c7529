#include "navsim/submission.h"

#include <cmath>

#include "common/atomic_file.h"
#include "common/error.h"
#include "navsim/pickle.h"
#include "navsim/pickle_writer.h"

namespace sgdrive {
namespace {

constexpr const char* kTrajectoryModule = "navsim.common.dataclasses";
constexpr const char* kSamplingModule = "nuplan.planning.simulation.trajectory.trajectory_sampling";

void write_stage(pickle::Writer& w, const std::map<std::string, Trajectory>& stage) {
  w.begin_list();
  w.begin_dict();
  for (const auto& [token, t] : stage) {
    w.string(token);
    w.begin_object(kTrajectoryModule, "Trajectory");
    w.begin_dict();
    std::vector<float> poses;
    for (const SE2& p : t.poses) poses.insert(poses.end(), {float(p.x), float(p.y), float(p.heading)});
    w.string("poses");
    w.array(poses, {int64_t(t.poses.size()), 3});
    w.string("trajectory_sampling");
    w.begin_object(kSamplingModule, "TrajectorySampling");
    w.begin_dict();
    w.string("num_poses"), w.integer(int64_t(t.poses.size()));
    w.string("time_horizon"), w.real(double(t.poses.size()) * t.interval_s);
    w.string("interval_length"), w.real(t.interval_s);
    w.end_dict();
    w.end_object();
    w.end_dict();
    w.end_object();
  }
  w.end_dict();
  w.end_list();
}

std::map<std::string, Trajectory> read_stage(const pickle::Value& root, const char* key, const std::string& path) {
  std::map<std::string, Trajectory> out;
  const pickle::Value* stage = root.find(key);
  if (!stage) return out;
  const std::string what = path + ": " + key;
  // A list of {token: Trajectory} dicts; tag v1.0 pickled the one dict alone.
  const std::vector<pickle::Value> dicts =
      stage->is(pickle::Value::Kind::dict) ? std::vector<pickle::Value>{*stage} : stage->as_items(what);
  for (const pickle::Value& predictions : dicts) {
    require(predictions.is(pickle::Value::Kind::dict), "{}: expected a dict of token -> Trajectory", what);
    for (const auto& [k, v] : *predictions.entries) {
      const std::string token = k.as_string(what);
      const std::string at = what + " token " + token;
      require(v.is(pickle::Value::Kind::object) && v.text == std::string(kTrajectoryModule) + ".Trajectory",
              "{}: expected a navsim Trajectory, found {}", at, v.text.empty() ? pickle::kind_name(v.kind) : v.text);
      const pickle::Value* poses = v.find("poses");
      const pickle::Value* sampling = v.find("trajectory_sampling");
      require(poses && sampling && sampling->is(pickle::Value::Kind::object), "{}: poses or trajectory_sampling missing", at);
      std::vector<int64_t> shape;
      const std::vector<double> values = pickle::numbers(*poses, at + ": poses", &shape);
      require(shape.size() == 2 && shape[1] == 3, "{}: poses of shape {}, expected (N, 3)", at, fmt::join(shape, "x"));
      const pickle::Value* num_poses = sampling->find("num_poses");
      const pickle::Value* interval = sampling->find("interval_length");
      require(num_poses && interval, "{}: trajectory_sampling without num_poses or interval_length", at);
      require(num_poses->as_int(at + ": num_poses") == shape[0], "{}: {} poses for a sampling of {}", at, shape[0],
              num_poses->integer);
      Trajectory t;
      t.interval_s = interval->as_double(at + ": interval_length");
      require(std::isfinite(t.interval_s) && t.interval_s > 0, "{}: interval_length {}", at, t.interval_s);
      for (int64_t i = 0; i < shape[0]; ++i) {
        const double* p = &values[size_t(3 * i)];
        require(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]), "{}: pose {} is not finite", at, i);
        t.poses.push_back(SE2(p[0], p[1], p[2]));
      }
      require(out.emplace(token, std::move(t)).second, "{}: the token appears twice", at);
    }
  }
  return out;
}

}  // namespace

std::string submission_pickle(const Submission& s) {
  pickle::Writer w;
  w.begin_dict();
  w.string("team_name"), w.string(s.team.team_name);
  w.string("authors"), w.string(s.team.authors);
  w.string("email"), w.string(s.team.email);
  w.string("institution"), w.string(s.team.institution);
  w.string("country / region"), w.string(s.team.country);
  if (s.layout == SubmissionLayout::v1) {
    require(s.second_stage.empty(), "submission: NAVSIM v1.1's layout has no second stage");
    w.string("predictions"), write_stage(w, s.first_stage);
  } else {
    w.string("first_stage_predictions"), write_stage(w, s.first_stage);
    w.string("second_stage_predictions"), write_stage(w, s.second_stage);
  }
  w.end_dict();
  return w.finish();
}

Submission read_submission(const std::string& path) {
  const pickle::Value root = pickle::load_file(path);
  require(root.is(pickle::Value::Kind::dict), "{}: a submission is a dict, found {}", path, pickle::kind_name(root.kind));
  const bool v1 = root.find("predictions") != nullptr;
  require(v1 != (root.find("first_stage_predictions") != nullptr),
          "{}: expected either 'predictions' (NAVSIM v1.1) or 'first_stage_predictions' (v2)", path);
  Submission s;
  s.layout = v1 ? SubmissionLayout::v1 : SubmissionLayout::v2;
  auto text = [&](const char* key) {
    const pickle::Value* v = root.find(key);
    return v && v->is(pickle::Value::Kind::string) ? v->text : std::string();
  };
  s.team = {text("team_name"), text("authors"), text("email"), text("institution"), text("country / region")};
  if (v1) {
    s.first_stage = read_stage(root, "predictions", path);
  } else {
    s.first_stage = read_stage(root, "first_stage_predictions", path);
    s.second_stage = read_stage(root, "second_stage_predictions", path);
  }
  return s;
}

}  // namespace sgdrive
