// The stage-2 hidden-state cache: shards, f16 storage, resuming a killed writer, validation.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "query_cache_fixtures.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
using testing::add_scene;
using testing::CacheDir;
using testing::random_scene;

void expect_error(const std::function<void()>& f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no error (expected one naming '" << part << "')";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(QueryCache, WritesShardsAndReadsBatchesBack) {
  CacheDir dir("rw");
  QueryCacheWriter writer(dir.path(), {false, 2});
  for (int i = 0; i < 5; ++i) add_scene(writer, i);
  writer.finish();
  EXPECT_TRUE(fs::exists(dir.path("shard-00002.safetensors")));
  EXPECT_FALSE(fs::exists(dir.path("shard-00003.safetensors")));

  const QueryCache cache(dir.path());
  ASSERT_EQ(cache.size(), 5);
  EXPECT_EQ(cache.tokens()[3], "scene-3");
  EXPECT_EQ(cache.layout().width, 16);
  EXPECT_EQ(cache.layout().tokens[int(world_model::QueryGroup::kAgentFuture)], 2);
  const CachedBatch batch = cache.batch({4, 0});
  for (int k = 0; k < 2; ++k) {
    const auto s = random_scene(100 + (k == 0 ? 4 : 0));
    for (int g = 0; g < 5; ++g) EXPECT_TRUE(torch::equal(batch.inputs.states.groups[g][k], s.states.groups[g][0]));
    EXPECT_TRUE(torch::equal(batch.inputs.status[k], s.status));
    EXPECT_TRUE(torch::equal(batch.inputs.history[k], s.history));
    EXPECT_TRUE(torch::equal(batch.future[k], s.future));
  }
  EXPECT_EQ(batch.inputs.states.groups[0].sizes(), (std::vector<int64_t>{2, 4, 16}));
  expect_error([&] { cache.batch({5}); }, "outside [0, 5)");
}

TEST(QueryCache, Fp16HalvesTheQueryStatesAndKeepsTheRest) {
  CacheDir dir("fp16");
  QueryCacheWriter writer(dir.path(), {true, 8});
  add_scene(writer, 0, /*dream=*/false);  // 3 groups only
  writer.finish();
  const QueryCache cache(dir.path());
  EXPECT_TRUE(cache.layout().fp16);
  const CachedBatch batch = cache.batch({0});
  const auto s = random_scene(100, false);
  EXPECT_TRUE(torch::equal(batch.inputs.states.groups[0][0], s.states.groups[0][0].to(torch::kHalf).to(torch::kFloat)));
  EXPECT_FALSE(torch::equal(batch.inputs.states.groups[0][0], s.states.groups[0][0]));
  EXPECT_TRUE(torch::equal(batch.future[0], s.future));  // float32 on disk
  EXPECT_FALSE(batch.inputs.states.groups[int(world_model::QueryGroup::kOccFuture)].defined());
  const vlm::SafetensorsFile shard(dir.path("shard-00000.safetensors"));
  EXPECT_EQ(shard.entry("occ").dtype, vlm::StDtype::F16);
  EXPECT_EQ(shard.entries().count("occ_future"), 0u);
  expect_error([&] { QueryCacheWriter(dir.path(), {false, 8}); }, "stores f16");
}

// A killed run loses its unwritten shard only; a new writer skips what is cached and continues.
TEST(QueryCache, AKilledWriterIsResumed) {
  CacheDir dir("resume");
  {
    QueryCacheWriter writer(dir.path(), {false, 2});
    for (int i = 0; i < 3; ++i) add_scene(writer, i);  // scene-2 stays buffered: "killed" before finish
  }
  QueryCacheWriter writer(dir.path(), {false, 2});
  EXPECT_EQ(writer.size(), 2);
  EXPECT_TRUE(writer.contains("scene-1"));
  EXPECT_FALSE(writer.contains("scene-2"));
  for (int i = 0; i < 5; ++i)
    if (!writer.contains("scene-" + std::to_string(i))) add_scene(writer, i);
  writer.finish();
  const QueryCache cache(dir.path());
  EXPECT_EQ(cache.tokens(), (std::vector<std::string>{"scene-0", "scene-1", "scene-2", "scene-3", "scene-4"}));
  EXPECT_TRUE(torch::equal(cache.batch({2}).future[0], random_scene(102).future));
}

TEST(QueryCache, BadScenesAreRejected) {
  CacheDir dir("bad");
  QueryCacheWriter writer(dir.path(), {false, 4});
  add_scene(writer, 0);
  expect_error([&] { add_scene(writer, 0); }, "already cached");
  auto s = random_scene(1);
  s.states.groups[0] = torch::randn({1, 5, 16});
  expect_error([&] { writer.add("wide", s.states, s.status, s.history, s.future); }, "occ has shape [5, 16]");
  s = random_scene(1);
  s.future[2][1] = std::nan("");
  expect_error([&] { writer.add("nan", s.states, s.status, s.history, s.future); }, "future is not finite");
  s = random_scene(1, false);
  expect_error([&] { writer.add("no-dream", s.states, s.status, s.history, s.future); }, "occ_future");
  s = random_scene(1);
  expect_error([&] { writer.add("batch", s.states, s.status.view({2, 4}), s.history, s.future); }, "status");
  s = random_scene(1);
  expect_error([&] { writer.add("short", s.states, s.status, s.history, s.future.narrow(0, 0, 7)); },
               "future has shape [7, 3], the cache holds [8, 3]");
  // A rejected scene leaves nothing behind: the cache holds exactly the good ones.
  add_scene(writer, 1);
  writer.finish();
  const QueryCache cache(dir.path());
  EXPECT_EQ(cache.tokens(), (std::vector<std::string>{"scene-0", "scene-1"}));
  EXPECT_TRUE(torch::equal(cache.batch({1}).inputs.status[0], random_scene(101).status));
}

TEST(QueryCache, DamagedCachesNameTheFileAndField) {
  CacheDir dir("damaged");
  {
    QueryCacheWriter writer(dir.path(), {false, 2});
    for (int i = 0; i < 4; ++i) add_scene(writer, i);
    writer.finish();
  }
  expect_error([&] { QueryCache(dir.path("nothing")); }, "no index.json");
  const std::string index = read_file(dir.path("index.json"));
  auto with_index = [&](const std::string& text, const std::string& part) {
    write_file_atomic(dir.path("index.json"), text);
    expect_error([&] { QueryCache{dir.path()}; }, part);
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string text = index;
    text.replace(text.find(from), from.size(), to);
    return text;
  };
  with_index(replaced("\"width\": 16", "\"width\": 15"), "tensor 'occ' has shape [2, 4, 16], index.json gives [2, 4, 15]");
  with_index(replaced("\"scene-1\"", "\"scene-1\", \"scene-9\""), "shard-00000.safetensors: tensor");
  with_index(replaced("\"scene-3\"", "\"scene-0\""), "scene-0 appears twice");
  with_index(replaced("\"poses\"", "\"pose\""), "missing field 'poses'");
  with_index("[1]", "expected a JSON object");
  write_file_atomic(dir.path("index.json"), index);
  fs::remove(dir.path("shard-00001.safetensors"));
  expect_error([&] { QueryCache{dir.path()}; }, "shard-00001.safetensors named by index.json is missing");
  std::ofstream(dir.path("shard-00001.safetensors")) << "garbage";
  expect_error([&] { QueryCache{dir.path()}; }, "shard-00001.safetensors");
}

}  // namespace
}  // namespace sgdrive
