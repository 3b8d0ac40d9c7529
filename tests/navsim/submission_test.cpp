// NAVSIM submission pickles: one that Python's pickle writes from stand-ins of NAVSIM's own
// dataclasses, read here; one written here, read back by Python.
#include "navsim/submission.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "fixtures.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

const fs::path& folder() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("sgdrive-submission-" + std::to_string(::getpid()));
    fs::create_directories(d);
    const std::string command = "/usr/bin/python3 " + std::string(SGDRIVE_SOURCE_DIR) +
                                "/tests/navsim/fixtures/submission.py write " + d.string();
    EXPECT_EQ(std::system(command.c_str()), 0);
    static const std::string remove = d.string();
    std::atexit([] { fs::remove_all(remove); });
    return d;
  }();
  return dir;
}

TEST(Submission, ReadsWhatNavsimsScriptPickles) {
  const Submission s = read_submission((folder() / "submission.pkl").string());
  EXPECT_EQ(s.team.team_name, "team");
  EXPECT_EQ(s.team.country, "Nowhere");
  ASSERT_EQ(s.first_stage.size(), 3u);
  const Trajectory& t = s.first_stage.at("fedcba9876543210");
  ASSERT_EQ(t.poses.size(), 8u);
  EXPECT_EQ(t.interval_s, 0.5);
  EXPECT_EQ(t.poses[7].x, double(float(1.5 * 8 + 1)));
  EXPECT_EQ(t.poses[7].y, double(0.7f));  // float32 as pickled
  const Trajectory& other = s.first_stage.at("00000000deadbeef");  // its own sampling
  EXPECT_EQ(other.poses.size(), 4u);
  EXPECT_EQ(other.interval_s, 1.0);
  EXPECT_TRUE(s.second_stage.empty());
  EXPECT_EQ(s.layout, SubmissionLayout::v2);
  // NAVSIM v1.1's layout, and tag v1.0's: the same trajectories.
  for (const char* name : {"submission_v1.pkl", "submission_v1_0.pkl"}) {
    const Submission v1 = read_submission((folder() / name).string());
    EXPECT_EQ(v1.layout, SubmissionLayout::v1) << name;
    ASSERT_EQ(v1.first_stage.size(), 3u) << name;
    EXPECT_EQ(v1.first_stage.at("fedcba9876543210").poses[7].x, t.poses[7].x) << name;
    EXPECT_EQ(v1.team.team_name, "team");
  }
}

// What fixtures/submission.py's `check` prints of `submission` written to a file; "" (with a
// failure) when Python fails.
std::string python_reads(const Submission& submission) {
  const fs::path file = folder() / "ours.pkl";
  write_file_atomic(file.string(), submission_pickle(submission));
  const std::string command = "/usr/bin/python3 " + std::string(SGDRIVE_SOURCE_DIR) +
                              "/tests/navsim/fixtures/submission.py check " + folder().string() + " " + file.string();
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) {
    ADD_FAILURE() << "cannot run " << command;
    return "";
  }
  std::string output;
  char buffer[256];
  while (fgets(buffer, sizeof buffer, pipe)) output += buffer;
  if (pclose(pipe) != 0) {
    ADD_FAILURE() << output;
    return "";
  }
  return output;
}

TEST(Submission, PythonReadsWhatIsWrittenHere) {
  Submission s;
  s.team = {"sgdrive", "me", "me@example.org", "lab", "Somewhere"};
  for (int k = 0; k < 2; ++k) {
    Trajectory t;
    for (int i = 1; i <= 8; ++i) t.poses.push_back(SE2(2.0 * i + k, 0.25 * i, 0.0625 * i));
    s.first_stage[k ? "bbbbbbbbbbbbbbbb" : "aaaaaaaaaaaaaaaa"] = t;
  }
  EXPECT_EQ(python_reads(s),
            "team sgdrive Somewhere\n"
            "layout v2\n"
            "aaaaaaaaaaaaaaaa 16.0 2.0 0.5\n"
            "bbbbbbbbbbbbbbbb 17.0 2.0 0.5\n"
            "second 0\n");
  // And sgdrive reads its own file back.
  EXPECT_EQ(read_submission((folder() / "ours.pkl").string()).first_stage.at("bbbbbbbbbbbbbbbb").poses[7].x, 17.0);

  // NAVSIM v1.1's layout ('predictions'), as the PDMS leaderboard reads it.
  s.layout = SubmissionLayout::v1;
  EXPECT_EQ(python_reads(s),
            "team sgdrive Somewhere\n"
            "layout v1.1\n"
            "aaaaaaaaaaaaaaaa 16.0 2.0 0.5\n"
            "bbbbbbbbbbbbbbbb 17.0 2.0 0.5\n");
  s.second_stage = s.first_stage;
  EXPECT_THROW(submission_pickle(s), Error);  // v1.1 has no second stage
}

TEST(Submission, BadSubmissionsNameFileAndToken) {
  const fs::path file = folder() / "bad.pkl";
  Submission s;
  Trajectory t;
  t.poses = {SE2(std::nan(""), 0, 0)};
  s.first_stage["cccccccccccccccc"] = t;
  write_file_atomic(file.string(), submission_pickle(s));
  try {
    read_submission(file.string());
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("token cccccccccccccccc: pose 0 is not finite"), std::string::npos) << e.what();
  }
  write_file_atomic(file.string(), read_file((folder() / "submission.pkl").string()).substr(0, 300));
  EXPECT_THROW(read_submission(file.string()), Error);
}

}  // namespace
}  // namespace sgdrive
