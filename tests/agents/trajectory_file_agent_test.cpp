#include "agents/trajectory_file_agent.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "common/error.h"

namespace sgdrive {
namespace {

std::string write(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("sgdrive-trajectories-" + name);
  std::ofstream(path) << text;
  return path.string();
}

AgentInput input_for(const std::string& token) {
  AgentInput input;
  input.token = token;
  return input;
}

// Eight poses 1 m apart along x, heading 0.01·k: "x,y,heading" per pose.
std::string pose(int k) { return fmt::format("{},{},{}", k + 1, 0.5 * k, 0.01 * k); }

void expect_straight(const Trajectory& t) {
  ASSERT_EQ(t.poses.size(), 8u);
  for (int k = 0; k < 8; ++k) {
    EXPECT_EQ(t.poses[k].x, k + 1);
    EXPECT_EQ(t.poses[k].y, 0.5 * k);
    EXPECT_EQ(t.poses[k].heading, 0.01 * k);
  }
  EXPECT_EQ(t.interval_s, 0.5);
}

TEST(TrajectoryFile, JsonMapsTokensToPoses) {
  std::string poses;
  for (int k = 0; k < 8; ++k) poses += (k ? ",[" : "[") + pose(k) + "]";
  const std::string path = write("a.json", "{\"scene-a\": [" + poses + "], \"short\": [[1, 2, 3]], "
                                           "\"text\": [[1, \"y\", 3]]}");
  const TrajectoryFileAgent agent(path);
  expect_straight(agent.plan(input_for("scene-a")));
  EXPECT_EQ(agent.entries().size(), 3u);
  // A wrong pose count or a pose that is not three numbers fails that token only.
  try {
    agent.plan(input_for("short"));
    FAIL() << "a 1-pose trajectory was planned";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("1 poses, expected 8"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(agent.plan(input_for("text")), Error);
  try {
    agent.plan(input_for("absent"));
    FAIL() << "a token missing from the file was planned";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no trajectory for scene absent"), std::string::npos) << e.what();
  }
}

TEST(TrajectoryFile, CsvLongAndWideGiveTheSamePoses) {
  std::string long_csv = "token,pose,x,y,heading\n";
  for (int k = 7; k >= 0; --k) long_csv += "scene-a," + std::to_string(k) + "," + pose(k) + "\r\n";  // any order, CRLF
  std::string wide_csv = "token";
  for (int k = 0; k < 8; ++k) wide_csv += fmt::format(",x_{0},y_{0},heading_{0}", k);
  wide_csv += "\nscene-a";
  for (int k = 0; k < 8; ++k) wide_csv += "," + pose(k);
  wide_csv += "\n";
  expect_straight(TrajectoryFileAgent(write("long.csv", long_csv)).plan(input_for("scene-a")));
  expect_straight(TrajectoryFileAgent(write("wide.csv", wide_csv)).plan(input_for("scene-a")));
}

TEST(TrajectoryFile, NonFinitePosesOrGapsFailTheirTokenOnly) {
  std::string csv = "token,pose,x,y,heading\n";
  for (int k = 0; k < 8; ++k) csv += "good," + std::to_string(k) + "," + pose(k) + "\n";
  for (int k = 0; k < 8; ++k) csv += "nan," + std::to_string(k) + "," + (k == 3 ? "1,nan,0" : pose(k)) + "\n";
  for (int k = 0; k < 8; ++k) csv += "inf," + std::to_string(k) + "," + (k == 5 ? "inf,0,0" : pose(k)) + "\n";
  for (int k = 0; k < 9; ++k)
    if (k != 4) csv += "gap," + std::to_string(k) + "," + pose(k % 8) + "\n";
  const TrajectoryFileAgent agent(write("mixed.csv", csv));
  expect_straight(agent.plan(input_for("good")));
  for (const char* bad : {"nan", "inf", "gap"}) EXPECT_THROW(agent.plan(input_for(bad)), Error) << bad;
  EXPECT_NE(agent.entries().at("nan").error.find("pose 3"), std::string::npos);
  EXPECT_NE(agent.entries().at("inf").error.find("pose 5"), std::string::npos);
  EXPECT_NE(agent.entries().at("gap").error.find("numbered"), std::string::npos);
}

void expect_file_error(const std::string& name, const std::string& text, const std::string& message) {
  const std::string path = write(name, text);
  try {
    read_trajectory_file(path);
    FAIL() << name << " was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

TEST(TrajectoryFile, MalformedFilesAreErrorsNamingFileAndLine) {
  expect_file_error("header.csv", "token,x,y\n", "line 1: header");
  expect_file_error("cells.csv", "token,pose,x,y,heading\na,0,1,2\n", "line 2: 4 cells");
  expect_file_error("number.csv", "token,pose,x,y,heading\na,0,1,2,3\na,1,one,2,3\n", "line 3: 'one' is not a number");
  expect_file_error("index.csv", "token,pose,x,y,heading\na,0.5,1,2,3\n", "is not an index");
  expect_file_error("twice.csv", "token,pose,x,y,heading\na,0,1,2,3\na,0,1,2,3\n", "pose 0 appears twice");
  expect_file_error("empty.csv", "", "empty file");
  expect_file_error("array.json", "[1, 2]", "expected an object");
  expect_file_error("syntax.json", "{\"a\": [", "");
  expect_file_error("poses.json", "{\"a\": 3}", "token 'a'");
  expect_file_error("type.txt", "", "expected a .json, .csv or .pkl");
  EXPECT_THROW(read_trajectory_file("/nonexistent/trajectories.csv"), Error);
}

}  // namespace
}  // namespace sgdrive
