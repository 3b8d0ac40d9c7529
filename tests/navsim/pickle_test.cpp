// The restricted unpickler on pickles that Python itself writes (pickle, numpy; protocols 2, 4 and
// 5), on hand-made bad ones, and on a global it must refuse.
#include "navsim/pickle.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "fixtures.h"

namespace sgdrive::pickle {
namespace {

namespace fs = std::filesystem;

// An OpenScene-like frame (docs/reference/navsim.md §11.1), written by Debian's python3 with numpy.
constexpr const char* kFixtureScript = R"(
import pickle, sys, numpy as np
frame = {
    'token': 'a1b2c3d4e5f60718', 'timestamp': 1630335846450173, 'frame_idx': 7,
    'roadblock_ids': ['12345', '67890'], 'sample_prev': None, 'is_red': True,
    'ego2global_translation': np.array([664123.25, 3997456.5, 0.0]),
    'ego_dynamic_state': [4.5, -0.25, 0.125, 0.0],
    'traffic_lights': [(52301, True), (52302, False)],
    'driving_command': np.array([0, 1, 0, 0], dtype=np.int64),
    'anns': {'gt_boxes': np.arange(14, dtype=np.float64).reshape(2, 7) / 4,
             'gt_names': np.array(['vehicle', 'pedestrian'], dtype=object),
             'track_tokens': np.array(['t0', 't1'])},
    'scalar': np.float64(2.5), 'count': np.int64(-3), 'flag': np.bool_(True),
    'big': 2**40, 'neg': -70000, 'raw': b'\x00\xffab',
}
for protocol in (2, 4, 5):
    with open(f'{sys.argv[1]}/frame{protocol}.pkl', 'wb') as f:
        pickle.dump([frame, frame], f, protocol=protocol)
)";

fs::path fixtures() {
  static const fs::path dir = python_fixtures("pickle", kFixtureScript);
  return dir;
}

void expect_frame(const Value& frame) {
  EXPECT_EQ(frame.at("token").as_string("token"), "a1b2c3d4e5f60718");
  EXPECT_EQ(frame.at("timestamp").as_int("timestamp"), 1630335846450173);
  EXPECT_EQ(frame.at("frame_idx").as_int("frame_idx"), 7);
  EXPECT_EQ(frame.at("roadblock_ids").as_items("ids")[1].as_string("id"), "67890");
  EXPECT_TRUE(frame.at("sample_prev").is(Value::Kind::none));
  EXPECT_TRUE(frame.at("is_red").boolean);
  const Array& t = frame.at("ego2global_translation").as_array("translation");
  ASSERT_EQ(t.dtype, "<f8");
  ASSERT_EQ(t.shape, std::vector<int64_t>{3});
  double xyz[3];
  std::memcpy(xyz, t.data.data(), sizeof xyz);
  EXPECT_EQ(xyz[0], 664123.25);
  EXPECT_EQ(xyz[1], 3997456.5);
  EXPECT_EQ(frame.at("ego_dynamic_state").as_items("dyn")[1].as_double("vy"), -0.25);
  const std::vector<Value>& lights = frame.at("traffic_lights").as_items("lights");
  ASSERT_EQ(lights.size(), 2u);
  EXPECT_EQ(lights[0].as_items("light")[0].as_int("id"), 52301);
  EXPECT_FALSE(lights[1].as_items("light")[1].boolean);
  EXPECT_EQ(frame.at("driving_command").as_array("command").dtype, "<i8");
  const Value& anns = frame.at("anns");
  const Array& boxes = anns.at("gt_boxes").as_array("boxes");
  ASSERT_EQ(boxes.shape, (std::vector<int64_t>{2, 7}));
  double b[14];
  std::memcpy(b, boxes.data.data(), sizeof b);
  EXPECT_EQ(b[8], 2.0);  // row 1, column 1: 8 / 4
  const Array& names = anns.at("gt_names").as_array("names");
  ASSERT_EQ(names.dtype, "|O");
  EXPECT_EQ(names.objects[1].as_string("name"), "pedestrian");
  EXPECT_EQ(anns.at("track_tokens").as_array("tracks").dtype, "<U2");  // a fixed-width unicode array
  EXPECT_EQ(frame.at("scalar").as_double("scalar"), 2.5);
  EXPECT_EQ(frame.at("count").as_int("count"), -3);
  EXPECT_TRUE(frame.at("flag").boolean);
  EXPECT_EQ(frame.at("big").as_int("big"), int64_t(1) << 40);
  EXPECT_EQ(frame.at("neg").as_int("neg"), -70000);
  EXPECT_EQ(frame.at("raw").text, std::string("\x00\xff" "ab", 4));
}

TEST(Pickle, ReadsWhatPythonWritesInProtocols2To5) {
  for (int protocol : {2, 4, 5}) {
    SCOPED_TRACE(protocol);
    const Value frames = load_file((fixtures() / ("frame" + std::to_string(protocol) + ".pkl")).string());
    const std::vector<Value>& list = frames.as_items("frames");
    ASSERT_EQ(list.size(), 2u);
    expect_frame(list[0]);
    expect_frame(list[1]);  // the memoised second reference
  }
}

void expect_error(const std::string& bytes, const std::string& needle) {
  try {
    load(bytes, "bad.pkl");
    ADD_FAILURE() << "no error for " << needle;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.pkl: byte"), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

TEST(Pickle, BadInputIsOneErrorNamingFileAndOffset) {
  std::ifstream in(fixtures() / "frame4.pkl", std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(good.size(), 100u);
  expect_error(good.substr(0, good.size() / 2), "truncated");
  // os.system by GLOBAL: refused before anything is called.
  expect_error(std::string("\x80\x02" "cos\nsystem\n" "X\x02\x00\x00\x00ls" "\x85R.", 23), "global 'os.system' is not allowed");
  // A 4 GiB string announced by an 11-byte file.
  expect_error(std::string("\x80\x02X\xff\xff\xff\xff" "ab.", 10), "truncated");
  expect_error(std::string("\x80\x02\x01.", 4), "opcode 0x01");
  expect_error(std::string("\x80\x09N.", 4), "pickle protocol 9");
  expect_error(std::string("\x80\x02h\x05.", 5), "memo entry 5");
}

TEST(Pickle, NestingIsBoundedAndCyclesRefused) {
  std::string deep = "\x80\x02" + std::string(100, ']') + std::string(99, 'a') + ".";
  expect_error(deep, "nested deeper than 64");
  std::string shallow = "\x80\x02" + std::string(10, ']') + std::string(9, 'a') + ".";
  EXPECT_EQ(load(shallow, "ok.pkl").as_items("outer").size(), 1u);
  expect_error(std::string("\x80\x02]q\x00h\x00" "a.", 9), "appended to itself");
  // A list stored in another, then changed through the memo.
  expect_error(std::string("\x80\x02]q\x00]h\x00" "ah\x00K\x01" "a.", 15), "changed after it was stored");
}

// Every truncation and thousands of single-byte corruptions of a real pickle either load or give
// sgdrive's Error, never another exception or a crash.
TEST(Pickle, CorruptedPicklesFailCleanly) {
  std::ifstream in(fixtures() / "frame2.pkl", std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const int errors = expect_clean_failures(good, 12345, 5000, [](const std::string& bytes) { load(bytes, "corrupt.pkl"); });
  EXPECT_GE(errors, int(good.size()));  // no truncation loads
}

}  // namespace
}  // namespace sgdrive::pickle
