#include "agents/trajectory_file_agent.h"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/config.h"
#include "navsim/submission.h"

namespace sgdrive {
namespace {

constexpr int kPoses = 8;  // NAVSIM's default sampling: 4 s at 0.5 s (docs/reference/navsim.md §1)

// The token's error when its poses cannot be scored, else empty.
std::string check_poses(const std::vector<SE2>& poses) {
  if (int(poses.size()) != kPoses) return fmt::format("{} poses, expected {}", poses.size(), kPoses);
  for (size_t k = 0; k < poses.size(); ++k)
    if (!std::isfinite(poses[k].x) || !std::isfinite(poses[k].y) || !std::isfinite(poses[k].heading))
      return fmt::format("pose {} ({}, {}, {}) is not finite", k, poses[k].x, poses[k].y, poses[k].heading);
  return "";
}

SuppliedTrajectory supplied(std::vector<SE2> poses) {
  SuppliedTrajectory s;
  s.error = check_poses(poses);
  s.trajectory.poses = std::move(poses);
  return s;
}

std::map<std::string, SuppliedTrajectory> read_json(const std::string& path) {
  const nlohmann::json root = read_json_file(path);
  require(root.is_object(), "{}: expected an object {{\"<token>\": [[x, y, heading], ...]}}, got {}", path,
          root.type_name());
  std::map<std::string, SuppliedTrajectory> out;
  for (const auto& [token, poses] : root.items()) {
    require(poses.is_array(), "{}: token '{}': expected an array of [x, y, heading] poses, got {}", path, token,
            poses.type_name());
    std::vector<SE2> parsed;
    std::string error;
    for (size_t k = 0; k < poses.size() && error.empty(); ++k) {
      const nlohmann::json& p = poses[k];
      if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number())
        error = fmt::format("pose {} is {}, expected [x, y, heading] numbers", k, p.dump());
      else
        parsed.emplace_back(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
    }
    out[token] = error.empty() ? supplied(std::move(parsed)) : SuppliedTrajectory{{}, error};
  }
  return out;
}

std::vector<std::string> split_csv_line(std::string line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::vector<std::string> cells;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

// A CSV cell as a number: the whole cell must parse ("nan" and "inf" do, and are kept, so the
// token they belong to fails on its own rather than the whole file).
double number(const std::string& cell, const std::string& where) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  require(!cell.empty() && end == cell.c_str() + cell.size() && errno != ERANGE, "{}: '{}' is not a number", where,
          cell);
  return v;
}

std::vector<std::string> wide_header() {
  std::vector<std::string> header{"token"};
  for (int k = 0; k < kPoses; ++k)
    for (const char* name : {"x", "y", "heading"}) header.push_back(fmt::format("{}_{}", name, k));
  return header;
}

std::map<std::string, SuppliedTrajectory> read_csv(const std::string& path) {
  std::ifstream in(path);
  require(in.good(), "{}: cannot open", path);
  std::string line;
  require(bool(std::getline(in, line)), "{}: empty file, expected a header line", path);
  const std::vector<std::string> header = split_csv_line(line);
  const std::vector<std::string> long_header{"token", "pose", "x", "y", "heading"};
  const bool wide = header == wide_header();
  require(wide || header == long_header,
          "{}: line 1: header '{}' is neither 'token,pose,x,y,heading' nor 'token,x_0,y_0,heading_0,...,heading_7'",
          path, line);
  std::map<std::string, std::map<long, SE2>> long_rows;  // token -> pose index -> pose
  std::map<std::string, SuppliedTrajectory> out;
  for (size_t line_no = 2; std::getline(in, line); ++line_no) {
    if (line.empty() || line == "\r") continue;
    const std::string where = fmt::format("{}: line {}", path, line_no);
    const std::vector<std::string> cells = split_csv_line(line);
    require(cells.size() == header.size(), "{}: {} cells, the header has {}", where, cells.size(), header.size());
    const std::string& token = cells[0];
    require(!token.empty(), "{}: empty token", where);
    if (wide) {
      require(!out.count(token), "{}: token '{}' appears twice", where, token);
      std::vector<SE2> poses;
      for (int k = 0; k < kPoses; ++k)
        poses.emplace_back(number(cells[1 + 3 * k], where), number(cells[2 + 3 * k], where),
                           number(cells[3 + 3 * k], where));
      out[token] = supplied(std::move(poses));
      continue;
    }
    const double index = number(cells[1], where);
    require(index >= 0 && index == std::floor(index) && index < 1e6, "{}: pose '{}' is not an index 0, 1, ...", where,
            cells[1]);
    auto& poses = long_rows[token];
    require(!poses.count(long(index)), "{}: token '{}' pose {} appears twice", where, token, cells[1]);
    poses[long(index)] = SE2(number(cells[2], where), number(cells[3], where), number(cells[4], where));
  }
  for (auto& [token, poses] : long_rows) {
    std::vector<SE2> ordered;
    long expected = 0;
    bool contiguous = true;
    for (const auto& [index, pose] : poses) {
      contiguous = contiguous && index == expected++;
      ordered.push_back(pose);
    }
    out[token] = contiguous ? supplied(std::move(ordered))
                            : SuppliedTrajectory{{}, fmt::format("poses {}…{} are not numbered 0, 1, …",
                                                                 poses.begin()->first, poses.rbegin()->first)};
  }
  return out;
}

// A NAVSIM submission's first-stage predictions, with their own sampling (the scorer says whether
// it takes it); second-stage tokens name two-stage synthetic scenes, which no data set here holds.
std::map<std::string, SuppliedTrajectory> read_submission_file(const std::string& path) {
  std::map<std::string, SuppliedTrajectory> out;
  for (auto& [token, trajectory] : read_submission(path).first_stage) out[token].trajectory = std::move(trajectory);
  return out;
}

}  // namespace

std::map<std::string, SuppliedTrajectory> read_trajectory_file(const std::string& path) {
  require(std::filesystem::is_regular_file(path), "--trajectories '{}': no such file", path);
  const std::string extension = std::filesystem::path(path).extension().string();
  if (extension == ".json") return read_json(path);
  if (extension == ".csv") return read_csv(path);
  if (extension == ".pkl") return read_submission_file(path);
  fail("--trajectories '{}': expected a .json, .csv or .pkl (NAVSIM submission) file", path);
}

TrajectoryFileAgent::TrajectoryFileAgent(const std::string& path) : path_(path), entries_(read_trajectory_file(path)) {}

Trajectory TrajectoryFileAgent::plan(const AgentInput& input) const {
  auto it = entries_.find(input.token);
  require(it != entries_.end(), "{}: no trajectory for scene {}", path_, input.token);
  require(it->second.error.empty(), "{}: scene {}: {}", path_, input.token, it->second.error);
  return it->second.trajectory;
}

}  // namespace sgdrive
