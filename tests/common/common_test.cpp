#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/image.h"
#include "common/parallel.h"
#include "common/presets.h"
#include "common/progress.h"
#include "common/rng.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  fs::path dir = fs::temp_directory_path() / ("sgdrive-common-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

// The message of the Error that `body` throws ("" when it throws none).
template <typename F>
std::string error_of(F body) {
  try {
    body();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Config, ReadsFieldsKeepsDefaultsAndRejectsUnknownKeys) {
  ConfigReader r(nlohmann::json::parse(R"({"a": 3, "nested": {"b": 0.5}})"), "test.json");
  int a = 1, missing = 7;
  double b = 0;
  r.get("a", a, 0, 10);
  r.get("missing", missing);
  ConfigReader nested = r.child("nested");
  nested.get("b", b);
  nested.finish();
  r.finish();
  EXPECT_EQ(a, 3);
  EXPECT_EQ(missing, 7);
  EXPECT_EQ(b, 0.5);

  ConfigReader extra(nlohmann::json::parse(R"({"a": 3, "typo": 1})"), "test.json");
  extra.get("a", a);
  try {
    extra.finish();
    FAIL() << "unknown key accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("typo"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("test.json"), std::string::npos);
  }
}

TEST(Config, RangeAndTypeErrorsNameTheField) {
  ConfigReader r(nlohmann::json::parse(R"({"lanes": 9, "name": 5, "sub": {"x": -1}})"), "cfg.json");
  int lanes = 1;
  std::string name;
  EXPECT_THROW(r.get("lanes", lanes, 1, 3), Error);
  try {
    r.get("name", name);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'name'"), std::string::npos);
  }
  ConfigReader sub = r.child("sub");
  double x = 0;
  try {
    sub.get("x", x, 0.0, 1.0);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cfg.json: sub"), std::string::npos);
  }
  int required = 0;
  EXPECT_THROW(r.require("absent", required), Error);
}

TEST(Config, MalformedFileNamesThePath) {
  fs::path p = temp_dir() / "bad.json";
  std::ofstream(p) << "{\"a\": 1,";
  try {
    read_json_file(p.string());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos);
  }
  EXPECT_THROW(read_json_file((temp_dir() / "absent.json").string()), Error);
  const fs::path fifo = temp_dir() / "fifo.json";  // would block a reader for ever
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(error_of([&] { read_json_file(fifo.string()); }), fifo.string() + ": not a regular file");
}

TEST(Config, NumbersAreTakenOnlyAsWrittenAndWithinTheirType) {
  const nlohmann::json c = parse_json(
      R"({"wraps": 4294967297, "huge": 4294967300, "frac": 2.7, "neg": -1, "big": 1e300, "ok": 12, "whole": 3.0,
          "list": [1, 2.5], "flag": 1})",
      "c.json");
  ConfigReader r(c, "c.json");
  int i = 0;
  uint32_t u = 0;
  size_t size = 0;
  float f = 0;
  std::vector<int> list;
  bool flag = false;
  EXPECT_EQ(error_of([&] { r.get("wraps", i); }), "c.json: field 'wraps' = 4294967297 is out of range [-2147483648, 2147483647]");
  EXPECT_EQ(error_of([&] { r.get("huge", u); }), "c.json: field 'huge' = 4294967300 is out of range [0, 4294967295]");
  EXPECT_EQ(error_of([&] { r.get("frac", i); }), "c.json: field 'frac' must be an integer, got 2.7");
  EXPECT_EQ(error_of([&] { r.get("whole", i); }), "c.json: field 'whole' must be an integer, got 3.0");
  EXPECT_EQ(error_of([&] { r.get("neg", size); }), "c.json: field 'neg' = -1 is out of range [0, 18446744073709551615]");
  EXPECT_EQ(error_of([&] { r.get("big", i); }), "c.json: field 'big' must be an integer, got 1e+300");
  EXPECT_EQ(error_of([&] { r.get("big", f); }), "c.json: field 'big' = 1e+300 is out of range");
  EXPECT_EQ(error_of([&] { r.get("list", list); }), "c.json: field 'list[1]' must be an integer, got 2.5");
  EXPECT_EQ(error_of([&] { r.get("flag", flag); }), "c.json: field 'flag' must be true or false, got 1");
  // A ranged field's error prints the value as written, not as converted.
  EXPECT_EQ(error_of([&] { r.get("neg", i, 0, 5); }), "c.json: field 'neg' = -1 is out of range [0, 5]");
  EXPECT_EQ(error_of([&] { r.get("wraps", i, 1, 65536); }), "c.json: field 'wraps' = 4294967297 is out of range [1, 65536]");
  EXPECT_EQ(error_of([&] { r.get("frac", i, 1, 65536); }), "c.json: field 'frac' must be an integer, got 2.7");
  r.get("ok", u);
  EXPECT_EQ(u, 12u);
}

TEST(Config, ParsingRefusesRepeatedKeysDeepNestingAndOverflowingNumbers) {
  EXPECT_EQ(error_of([] { parse_json(R"({"a": 1, "b": {"c": 1, "c": 2}})", "d.json"); }),
            "d.json: key 'c' appears twice in one object");
  EXPECT_EQ(error_of([] { parse_json(R"([{"c": 1}, {"c": 2}])", "d.json"); }), "");  // one per object
  const int deep = 100000;
  EXPECT_EQ(error_of([&] { parse_json(std::string(deep, '[') + std::string(deep, ']'), "deep.json"); }),
            fmt::format("deep.json: JSON nested deeper than {} levels", kMaxJsonDepth));
  EXPECT_EQ(error_of([&] { parse_json(std::string(kMaxJsonDepth, '[') + std::string(kMaxJsonDepth, ']'), "x"); }), "");
  EXPECT_EQ(error_of([] { parse_json(R"({"a": 1e400})", "n.json"); }), "n.json: number out of range at byte 11");
  EXPECT_EQ(error_of([] { parse_json(R"({"a": )", "s.json"); }), "s.json: invalid JSON at byte 7");
  EXPECT_TRUE(parse_json_or_null(R"({"step": 3)").is_null());
  EXPECT_EQ(parse_json_or_null(R"({"step": 3})")["step"], 3);
}

TEST(Presets, FileWithBaseMergesIntoTheBuiltinPreset) {
  const nlohmann::json tiny = load_preset_json("sgdrive", "tiny", "run config").json;
  fs::path p = temp_dir() / "variant.json";
  std::ofstream(p) << R"({"base": "tiny", "stage1a": {"steps": 3}, "qa": false})";
  const PresetJson variant = load_preset_json("sgdrive", p.string(), "run config");
  EXPECT_EQ(variant.where, p.string());
  EXPECT_FALSE(variant.json.contains("base"));
  EXPECT_EQ(variant.json["stage1a"]["steps"], 3);
  EXPECT_EQ(variant.json["qa"], false);
  // Keys the file leaves out keep the preset's values, inside a patched object too.
  EXPECT_EQ(variant.json["stage1a"]["lr"], tiny["stage1a"]["lr"]);
  EXPECT_EQ(variant.json["stage1b"], tiny["stage1b"]);
  EXPECT_EQ(variant.json.size(), tiny.size());

  std::ofstream(p) << R"({"base": "nonesuch"})";
  try {
    load_preset_json("sgdrive", p.string(), "run config");
    FAIL() << "accepted an unknown base";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nonesuch"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
  }
  std::ofstream(p) << R"({"base": 7})";
  EXPECT_THROW(load_preset_json("sgdrive", p.string(), "run config"), Error);
}

TEST(Rng, SameSeedSameStreamDifferentSeedsDiffer) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    uint64_t x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    EXPECT_NE(x, c.next_u64());
  }
  EXPECT_NE(derive_seed(1, 0), derive_seed(1, 1));
  EXPECT_EQ(Rng(5).derive(3).next_u64(), Rng(5).derive(3).next_u64());
}

TEST(Rng, DistributionsHaveTheirMoments) {
  Rng rng(7);
  const int n = 200000;
  double sum = 0, sum2 = 0, usum = 0;
  int64_t lo = 100, hi = -100;
  for (int i = 0; i < n; ++i) {
    double z = rng.normal(2.0, 3.0);
    sum += z, sum2 += z * z;
    double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    usum += u;
    int64_t k = rng.integer(-2, 2);
    lo = std::min(lo, k), hi = std::max(hi, k);
  }
  double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 2.0, 0.03);
  EXPECT_NEAR(var, 9.0, 0.1);
  EXPECT_NEAR(usum / n, 0.5, 0.005);
  EXPECT_EQ(lo, -2);
  EXPECT_EQ(hi, 2);
  std::vector<double> w{0, 1, 3};
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < 40000; ++i) counts[rng.choose(w)]++;
  EXPECT_EQ(counts[0], 0);
  EXPECT_NEAR(counts[2] / 40000.0, 0.75, 0.01);
}

TEST(Parallel, EveryItemOnceAndExceptionsPropagate) {
  for (int threads : {1, 2, 4}) {
    std::vector<int> hits(1000, 0);
    parallel_for(hits.size(), threads, [&](size_t i) { hits[i]++; });
    for (int h : hits) ASSERT_EQ(h, 1);
  }
  EXPECT_THROW(parallel_for(100, 2, [](size_t i) { if (i == 57) throw Error("item 57"); }), Error);
}

TEST(AtomicFile, WritesWholeFileAndUncommittedLeavesNothing) {
  fs::path p = temp_dir() / "out" / "file.txt";
  write_file_atomic(p.string(), "hello");
  EXPECT_EQ(read_file(p.string()), "hello");
  fs::path q = temp_dir() / "never.txt";
  {
    AtomicPath tmp(q.string());
    std::ofstream(tmp.temp_path()) << "partial";
  }
  EXPECT_FALSE(fs::exists(q));
  for (const auto& entry : fs::directory_iterator(temp_dir()))
    EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << entry.path();
}

TEST(Image, PngRoundTripIsExactJpegIsClose) {
  Image img(17, 9);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      uint8_t* p = img.at(x, y);
      p[0] = uint8_t(x * 15), p[1] = uint8_t(y * 28), p[2] = 200;
    }
  Image png = decode_image(encode_png(img), "test.png");
  EXPECT_EQ(png.width, 17);
  EXPECT_EQ(png.height, 9);
  EXPECT_EQ(png.pixels, img.pixels);
  Image jpg = decode_image(encode_jpeg(img, 95), "test.jpg");
  ASSERT_EQ(jpg.pixels.size(), img.pixels.size());
  double err = 0;
  for (size_t i = 0; i < img.pixels.size(); ++i) err += std::abs(int(jpg.pixels[i]) - int(img.pixels[i]));
  EXPECT_LT(err / img.pixels.size(), 8.0);
  EXPECT_THROW(decode_image("not an image", "garbage.png"), Error);
}

TEST(Progress, ShortWorkWritesNothingWhenStderrIsNotATerminal) {
  if (Progress::mode() != Progress::Mode::lines) GTEST_SKIP() << "stderr is a terminal or SGDRIVE_QUIET is set";
  testing::internal::CaptureStderr();  // a file: lines mode
  {
    Progress progress("short", 3, "steps");
    progress.advance(3);
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

TEST(Progress, FormatsDurations) {
  EXPECT_EQ(format_duration(3.21), "3.2s");
  EXPECT_EQ(format_duration(65), "1m05s");
  EXPECT_EQ(format_duration(3725), "1h02m");
}

}  // namespace
}  // namespace sgdrive
