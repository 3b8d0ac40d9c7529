#include "model/vlm/safetensors.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "temp_dir.h"

namespace sgdrive::vlm {
namespace {

using testing::TempDir;

// The bytes of a safetensors file built by hand: length prefix, header text, data.
std::string file_bytes(const std::string& header, const std::string& data) {
  std::string out(8, '\0');
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((header.size() >> (8 * i)) & 0xff);
  return out + header + data;
}

std::string le16(uint16_t v) { return {static_cast<char>(v & 0xff), static_cast<char>(v >> 8)}; }
std::string le32(uint32_t v) { return le16(v & 0xffff) + le16(v >> 16); }

// The raw little-endian 16-bit words of one tensor's data in a written file.
std::vector<uint16_t> words16(const std::string& path, const std::string& name) {
  const std::string bytes = read_file(path);
  uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<uint8_t>(bytes[i]);
  auto header = nlohmann::json::parse(bytes.substr(8, n));
  uint64_t begin = header[name]["data_offsets"][0], end = header[name]["data_offsets"][1];
  std::vector<uint16_t> out;
  for (uint64_t at = 8 + n + begin; at < 8 + n + end; at += 2)
    out.push_back(static_cast<uint8_t>(bytes[at]) | (static_cast<uint8_t>(bytes[at + 1]) << 8));
  return out;
}

TEST(Safetensors, Bf16RoundTripHasHandComputedBitPatterns) {
  TempDir dir("bf16");
  // 1 + 2^-8 is halfway between bf16 0x3F80 and 0x3F81: round to even → 0x3F80;
  // 1 + 3·2^-8 is halfway between 0x3F81 and 0x3F82 → 0x3F82.
  torch::Tensor values = torch::tensor({1.0f, -2.0f, 0.5f, 3.0f, 1.00390625f, 1.01171875f});
  write_safetensors(dir.file("a.safetensors"), {{"w", values.to(torch::kBFloat16)}});
  EXPECT_EQ(words16(dir.file("a.safetensors"), "w"),
            (std::vector<uint16_t>{0x3F80, 0xC000, 0x3F00, 0x4040, 0x3F80, 0x3F82}));

  SafetensorsFile file(dir.file("a.safetensors"));
  EXPECT_EQ(file.entry("w").dtype, StDtype::BF16);
  torch::Tensor kept = file.read("w");
  EXPECT_EQ(kept.scalar_type(), torch::kBFloat16);
  torch::Tensor as_float = file.read("w", torch::kFloat32);
  EXPECT_EQ(as_float.scalar_type(), torch::kFloat32);
  EXPECT_TRUE(torch::equal(as_float, torch::tensor({1.0f, -2.0f, 0.5f, 3.0f, 1.0f, 1.015625f})));
}

TEST(Safetensors, F16AndF32RoundTrip) {
  TempDir dir("f16");
  torch::Tensor values = torch::tensor({1.0f, -2.0f, 0.5f, 65504.0f});
  write_safetensors(dir.file("a.safetensors"), {{"half", values.to(torch::kHalf)}, {"float", values.reshape({2, 2})}});
  EXPECT_EQ(words16(dir.file("a.safetensors"), "half"), (std::vector<uint16_t>{0x3C00, 0xC000, 0x3800, 0x7BFF}));
  // float 1.0 = 0x3F800000, -2.0 = 0xC0000000, 0.5 = 0x3F000000, 65504 = 0x477FE000: low word
  // first (little-endian).
  EXPECT_EQ(words16(dir.file("a.safetensors"), "float"),
            (std::vector<uint16_t>{0x0000, 0x3F80, 0x0000, 0xC000, 0x0000, 0x3F00, 0xE000, 0x477F}));
  SafetensorsFile file(dir.file("a.safetensors"));
  EXPECT_EQ(file.read("half").scalar_type(), torch::kHalf);
  EXPECT_TRUE(torch::equal(file.read("half", torch::kFloat32), values));
  EXPECT_EQ(file.read("float").sizes().vec(), (std::vector<int64_t>{2, 2}));
  EXPECT_TRUE(torch::equal(file.read("float"), values.reshape({2, 2})));
}

TEST(Safetensors, NonFiniteWeightsAreRefusedOnRead) {
  TempDir dir("nan");
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  write_safetensors(dir.file("a.safetensors"), {{"ok", torch::ones({2, 2})},
                                                {"nan", torch::tensor({1.f, nan}).to(torch::kBFloat16)},
                                                {"inf", torch::tensor({{0.f}, {-inf}})}});
  SafetensorsFile file(dir.file("a.safetensors"));
  EXPECT_TRUE(torch::equal(file.read("ok"), torch::ones({2, 2})));
  for (const std::string name : {"nan", "inf"})
    try {
      name == "inf" ? file.read_rows(name, 1, 1) : file.read(name, torch::kFloat32);
      ADD_FAILURE() << name << " read";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()),
                dir.file("a.safetensors") + ": tensor '" + name + "' holds NaN or infinite values (diverged or damaged)");
    }
  EXPECT_EQ(file.read_rows("inf", 0, 1).item<float>(), 0.f);  // the finite row alone is fine
}

TEST(Safetensors, ReadsAHandWrittenFile) {
  TempDir dir("hand");
  const std::string header =
      R"({"__metadata__":{"format":"pt"},"b":{"dtype":"BF16","shape":[1,2],"data_offsets":[8,12]},)"
      R"("a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})";
  // a = [1.5, -0.25] as float32, b = [[3, -1]] as bf16.
  const std::string data = le32(0x3FC00000) + le32(0xBE800000) + le16(0x4040) + le16(0xBF80);
  write_file_atomic(dir.file("hand.safetensors"), file_bytes(header, data));

  Checkpoint ckpt = Checkpoint::open(dir.file("hand.safetensors"));
  EXPECT_EQ(ckpt.names(), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(ckpt.metadata().at("format"), "pt");
  EXPECT_TRUE(torch::equal(ckpt.read("a"), torch::tensor({1.5f, -0.25f})));
  torch::Tensor b = ckpt.read("b");
  EXPECT_EQ(b.scalar_type(), torch::kBFloat16);
  EXPECT_EQ(b.sizes().vec(), (std::vector<int64_t>{1, 2}));
  EXPECT_TRUE(torch::equal(ckpt.read("b", torch::kFloat32), torch::tensor({{3.0f, -1.0f}})));
  EXPECT_EQ(ckpt.entry("b").begin, 8u);
  EXPECT_EQ(ckpt.entry("b").end, 12u);
}

TEST(Safetensors, WriterLaysTensorsOutInNameOrderWithAnAlignedHeader) {
  TempDir dir("layout");
  write_safetensors(dir.file("x.safetensors"), {{"b", torch::zeros({2})}, {"a", torch::zeros({3}, torch::kBFloat16)}},
                    {{"format", "pt"}});
  const std::string bytes = read_file(dir.file("x.safetensors"));
  uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<uint8_t>(bytes[i]);
  EXPECT_EQ(n % 8, 0u);
  EXPECT_EQ(bytes.size(), 8 + n + 3 * 2 + 2 * 4);
  auto header = nlohmann::json::parse(bytes.substr(8, n));
  EXPECT_EQ(header["__metadata__"]["format"], "pt");
  EXPECT_EQ(header["a"]["data_offsets"], nlohmann::json({0, 6}));
  EXPECT_EQ(header["b"]["data_offsets"], nlohmann::json({6, 14}));
  EXPECT_EQ(header["a"]["dtype"], "BF16");
  EXPECT_EQ(header["b"]["shape"], nlohmann::json({2}));
}

TEST(Safetensors, ShardedRoundTrip) {
  TempDir dir("sharded");
  TensorMap tensors;
  for (const char* name : {"a", "b", "c", "d"})  // 25 floats = 100 bytes each
    tensors[name] = torch::arange(25, torch::kFloat32) + static_cast<float>(name[0]);
  // 250-byte shards: a + b = 200 fit, c would make 300 → second shard c + d.
  std::string opened = write_checkpoint(dir.path(), tensors, 250, {{"format", "pt"}});
  EXPECT_EQ(opened, dir.file("model.safetensors.index.json"));
  auto index = nlohmann::json::parse(read_file(opened));
  EXPECT_EQ(index["metadata"]["total_size"], 400);
  EXPECT_EQ(index["weight_map"]["a"], "model-00001-of-00002.safetensors");
  EXPECT_EQ(index["weight_map"]["b"], "model-00001-of-00002.safetensors");
  EXPECT_EQ(index["weight_map"]["c"], "model-00002-of-00002.safetensors");
  EXPECT_EQ(index["weight_map"]["d"], "model-00002-of-00002.safetensors");
  EXPECT_EQ(SafetensorsFile(dir.file("model-00002-of-00002.safetensors")).entries().size(), 2u);

  for (const std::string& path : {dir.path(), opened}) {
    Checkpoint ckpt = Checkpoint::open(path);
    EXPECT_EQ(ckpt.names(), (std::vector<std::string>{"a", "b", "c", "d"}));
    EXPECT_EQ(ckpt.metadata().at("format"), "pt");
    for (const auto& [name, t] : tensors) EXPECT_TRUE(torch::equal(ckpt.read(name), t)) << name;
  }

  // Everything fits one shard: a single model.safetensors, and the old index is gone.
  std::string single = write_checkpoint(dir.path(), tensors, 1000);
  EXPECT_EQ(single, dir.file("model.safetensors"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("model.safetensors.index.json")));
  EXPECT_EQ(Checkpoint::open(dir.path()).names().size(), 4u);
}

// Opening `bytes` as a safetensors file fails with an Error naming the file and `problem`.
void expect_rejected(const std::string& bytes, const std::string& problem) {
  TempDir dir("bad");
  const std::string path = dir.file("bad.safetensors");
  write_file_atomic(path, bytes);
  try {
    SafetensorsFile file(path);
    ADD_FAILURE() << "accepted a file with: " << problem;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(problem), std::string::npos) << e.what();
  }
}

std::string one_tensor(const std::string& dtype, const std::string& shape, const std::string& offsets) {
  return R"({"w":{"dtype":")" + dtype + R"(","shape":)" + shape + R"(,"data_offsets":)" + offsets + "}}";
}

TEST(Safetensors, MalformedFilesGiveErrorsNamingTheProblem) {
  const std::string data8(8, '\0');
  expect_rejected("abc", "too short");
  expect_rejected(file_bytes("", ""), "invalid JSON");
  // Header length field larger than the rest of the file.
  std::string too_long = file_bytes("{}", "");
  too_long[0] = 100;
  expect_rejected(too_long, "header length 100 exceeds the 2 bytes");
  expect_rejected(file_bytes("{\"w\": [", ""), "invalid JSON");
  expect_rejected(file_bytes("[1, 2]", ""), "not a JSON object");
  expect_rejected(file_bytes(R"({"w": 3})", ""), "tensor 'w': header entry is not an object");
  expect_rejected(file_bytes(R"({"w":{"dtype":"F32","data_offsets":[0,8]}})", data8),
                  "tensor 'w': header entry lacks 'shape'");
  expect_rejected(file_bytes(one_tensor("Q7", "[2]", "[0,8]"), data8), "tensor 'w' has unknown dtype 'Q7'");
  expect_rejected(file_bytes(one_tensor("I64", "[1]", "[0,8]"), data8),
                  "tensor 'w' has dtype I64, which is not supported");
  expect_rejected(file_bytes(one_tensor("F32", "[-2]", "[0,8]"), data8),
                  "every 'shape' entry must be a non-negative integer");
  expect_rejected(file_bytes(one_tensor("F32", "[3]", "[0,8]"), data8),
                  "tensor 'w': data_offsets [0, 8] span 8 bytes but F32 [3] needs 12");
  expect_rejected(file_bytes(one_tensor("F32", "[2]", "[8,0]"), data8), "end before they begin");
  expect_rejected(file_bytes(one_tensor("F32", "[2]", "[0]"), data8), "'data_offsets' is not a [begin, end] pair");
  // Truncated data: the header promises 8 bytes, 4 are there.
  expect_rejected(file_bytes(one_tensor("F32", "[2]", "[0,8]"), std::string(4, '\0')),
                  "tensor 'w' data_offsets [0, 8] run past the 4-byte data section");
  expect_rejected(file_bytes(one_tensor("F32", "[2]", "[4,12]"), data8), "run past");
  expect_rejected(file_bytes(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                             R"("b":{"dtype":"F16","shape":[2],"data_offsets":[6,10]}})",
                             std::string(10, '\0')),
                  "tensors 'a' [0, 8] and 'b' [6, 10] overlap");
  expect_rejected(file_bytes(R"({"__metadata__":{"format":1}})", ""),
                  "'__metadata__' value of 'format' is not a string");
}

TEST(Safetensors, MissingFilesTensorsAndShardsAreNamed) {
  TempDir dir("missing");
  EXPECT_THROW(SafetensorsFile(dir.file("none.safetensors")), Error);
  try {
    Checkpoint::open(dir.path());
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("holds neither"), std::string::npos) << e.what();
  }

  write_safetensors(dir.file("s1.safetensors"), {{"a", torch::zeros({1})}});
  write_file_atomic(dir.file("x.index.json"), R"({"weight_map": {"a": "s1.safetensors", "b": "s1.safetensors"}})");
  try {
    Checkpoint::open(dir.file("x.index.json"));
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("tensor 'b' in"), std::string::npos) << e.what();
  }
  write_file_atomic(dir.file("y.index.json"), R"({"weight_map": {"a": "s2.safetensors"}})");
  try {
    Checkpoint::open(dir.file("y.index.json"));
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("s2.safetensors: cannot open"), std::string::npos) << e.what();
  }
  Checkpoint ckpt = Checkpoint::open(dir.file("s1.safetensors"));
  try {
    ckpt.read("nope");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no tensor named 'nope'"), std::string::npos);
  }
}

TEST(Safetensors, WriterRejectsOtherDtypes) {
  TempDir dir("dtype");
  try {
    write_safetensors(dir.file("x.safetensors"), {{"ids", torch::zeros({2}, torch::kLong)}});
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("tensor 'ids' has dtype Long"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir.file("x.safetensors")));
}

}  // namespace
}  // namespace sgdrive::vlm
