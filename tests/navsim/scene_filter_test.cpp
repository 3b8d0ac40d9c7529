// NAVSIM scene-filter yamls: the fixture's (written like the devkit's navtest.yaml), the devkit's
// all_scenes.yaml text, and broken ones.
#include "navsim/scene_filter.h"

#include <gtest/gtest.h>

#include <fstream>

#include "common/error.h"
#include "fixtures.h"

namespace sgdrive {
namespace {

TEST(SceneFilter, ReadsTheDevkitLayout) {
  const NavsimSceneFilter f = read_scene_filter((navsim_download() / "scene_filter.yaml").string());
  EXPECT_EQ(f.num_history_frames, 4);
  EXPECT_EQ(f.num_future_frames, 10);
  EXPECT_EQ(f.interval(), 1);
  EXPECT_TRUE(f.has_route);
  EXPECT_FALSE(f.max_scenes);
  ASSERT_TRUE(f.log_names);
  ASSERT_EQ(f.log_names->size(), 3u);
  EXPECT_EQ((*f.log_names)[0], "2021.05.12.22.00.38_veh-35_01008_01518");  // single-quoted
  EXPECT_EQ((*f.log_names)[1], "2021.06.07.12.54.00_veh-35_00001_00100");  // double-quoted
  ASSERT_TRUE(f.tokens);
  EXPECT_EQ(f.tokens->size(), 3u);
  EXPECT_EQ((*f.tokens)[0], "a1b2000000000003");
}

TEST(SceneFilter, NullsCommentsAndFlowLists) {
  // The devkit's all_scenes.yaml, comments included.
  const NavsimSceneFilter all = parse_scene_filter(R"(_target_: navsim.common.dataclasses.SceneFilter
_convert_: 'all'

num_history_frames: 4 # number of past frames to be extracted, frames are at 2Hz (1=ony current frame, 2=1 second)
num_future_frames: 10 # number of future frames to be extracted, frames are at 2Hz (10=5 seconds)
frame_interval: null # number of frames to skip between each scene, if null, extracted scenes are non-overlapping

has_route: true # only extract scenes with valid route information

max_scenes: null # maximum number of scenes to extract, if null, all scenes are extracted. If integer, scene loading stops when reaching it
log_names: null # list of log names to extract scenes from, if null, all logs are extracted
tokens: null # list of tokens to extract scenes from, if null, all tokens are extracted
)", "all_scenes.yaml");
  EXPECT_EQ(all.interval(), 14);  // null: non-overlapping
  EXPECT_FALSE(all.log_names);
  EXPECT_FALSE(all.tokens);
  const NavsimSceneFilter flow = parse_scene_filter(
      "frame_interval: 2\nhas_route: false\nmax_scenes: 5\nlog_names: ['a#1', \"b, c\", d]\ntokens:\n- 'it''s'\n", "f.yaml");
  EXPECT_EQ(flow.interval(), 2);
  EXPECT_FALSE(flow.has_route);
  EXPECT_EQ(*flow.max_scenes, 5);
  EXPECT_EQ(*flow.log_names, (std::vector<std::string>{"a#1", "b, c", "d"}));
  EXPECT_EQ(*flow.tokens, std::vector<std::string>{"it's"});
  EXPECT_TRUE(parse_scene_filter("log_names: []\n", "f.yaml").log_names->empty());
}

TEST(SceneFilter, BadFiltersNameTheFileLineAndKey) {
  const std::pair<const char*, const char*> cases[] = {
      {"num_frames: 4\n", "f.yaml:1: unknown scene filter key 'num_frames'"},
      {"has_route: yes please\n", "f.yaml:1: has_route must be true or false"},
      {"\nframe_interval: 0\n", "f.yaml:2: frame_interval must be an integer >= 1"},
      {"num_history_frames: four\n", "num_history_frames must be an integer"},
      {"tokens: 3\n", "f.yaml:1: tokens must be a list or null"},
      {"tokens: ['a'\n", "flow list must close"},
      {"tokens:\n  - 'a\n", "f.yaml:2: tokens: unterminated"},
      {"has_route: true\nhas_route: false\n", "f.yaml:2: key 'has_route' repeats line 1"},
      {"include_synthetic_scenes: true\n", "synthetic"},
      {"  indented: 1\n", "f.yaml:1: expected 'key: value'"},
  };
  for (const auto& [text, message] : cases) {
    try {
      parse_scene_filter(text, "f.yaml");
      ADD_FAILURE() << text << ": no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
}

TEST(SceneFilter, ReadsATrainTestSplit) {
  const auto path = navsim_download() / "navtest.yaml";
  std::ofstream(path) << "defaults:\n  - scene_filter: navtest\n\ndata_split: test\n";
  const NavsimSplit split = read_train_test_split(path.string());
  EXPECT_EQ(split.scene_filter, "navtest");
  EXPECT_EQ(split.data_split, "test");
  std::ofstream(path) << "data_split: test\n";
  EXPECT_THROW(read_train_test_split(path.string()), Error);
}

}  // namespace
}  // namespace sgdrive
