// VlmConfig presets, strict reading, and the checkpoint tensor list (docs/reference/internvl3.md §1, §5).
#include <gtest/gtest.h>

#include <map>

#include "model/vlm/internvl.h"
#include "model/vlm/vlm_config.h"

using namespace sgdrive;
using namespace sgdrive::vlm;

namespace {

using Shapes = std::map<std::string, std::vector<int64_t>>;

Shapes by_name(const std::vector<TensorSpec>& tensors) {
  Shapes out;
  for (const auto& t : tensors) out[t.name] = t.shape;
  return out;
}

// §5.2–§5.4 written out with the 2B numbers.
Shapes internvl3_2b_tables() {
  Shapes s;
  s["vision_model.embeddings.class_embedding"] = {1, 1, 1024};
  s["vision_model.embeddings.position_embedding"] = {1, 1025, 1024};
  s["vision_model.embeddings.patch_embedding.weight"] = {1024, 3, 14, 14};
  s["vision_model.embeddings.patch_embedding.bias"] = {1024};
  for (int i = 0; i < 24; ++i) {
    std::string p = "vision_model.encoder.layers." + std::to_string(i) + ".";
    s[p + "attn.qkv.weight"] = {3072, 1024};
    s[p + "attn.qkv.bias"] = {3072};
    s[p + "attn.proj.weight"] = {1024, 1024};
    s[p + "attn.proj.bias"] = {1024};
    s[p + "mlp.fc1.weight"] = {4096, 1024};
    s[p + "mlp.fc1.bias"] = {4096};
    s[p + "mlp.fc2.weight"] = {1024, 4096};
    s[p + "mlp.fc2.bias"] = {1024};
    for (const char* n : {"norm1.weight", "norm1.bias", "norm2.weight", "norm2.bias", "ls1", "ls2"}) s[p + n] = {1024};
  }
  s["mlp1.0.weight"] = {4096};
  s["mlp1.0.bias"] = {4096};
  s["mlp1.1.weight"] = {1536, 4096};
  s["mlp1.1.bias"] = {1536};
  s["mlp1.3.weight"] = {1536, 1536};
  s["mlp1.3.bias"] = {1536};
  s["language_model.model.embed_tokens.weight"] = {151674, 1536};
  for (int i = 0; i < 28; ++i) {
    std::string p = "language_model.model.layers." + std::to_string(i) + ".";
    s[p + "self_attn.q_proj.weight"] = {1536, 1536};
    s[p + "self_attn.q_proj.bias"] = {1536};
    s[p + "self_attn.k_proj.weight"] = {256, 1536};
    s[p + "self_attn.k_proj.bias"] = {256};
    s[p + "self_attn.v_proj.weight"] = {256, 1536};
    s[p + "self_attn.v_proj.bias"] = {256};
    s[p + "self_attn.o_proj.weight"] = {1536, 1536};
    s[p + "mlp.gate_proj.weight"] = {8960, 1536};
    s[p + "mlp.up_proj.weight"] = {8960, 1536};
    s[p + "mlp.down_proj.weight"] = {1536, 8960};
    s[p + "input_layernorm.weight"] = {1536};
    s[p + "post_attention_layernorm.weight"] = {1536};
  }
  s["language_model.model.norm.weight"] = {1536};
  s["language_model.lm_head.weight"] = {151674, 1536};
  return s;
}

int64_t count_with_prefix(const std::vector<TensorSpec>& tensors, const std::string& prefix) {
  int64_t n = 0;
  for (const auto& t : tensors)
    if (t.name.rfind(prefix, 0) == 0) n += t.numel();
  return n;
}

}  // namespace

TEST(VlmConfig, PresetsHaveTheSpecSizes) {
  VlmConfig big = load_vlm_config("internvl3-2b");
  EXPECT_EQ(big.tokens_per_tile(), 256);   // §1: (448/14)² / 4
  EXPECT_EQ(big.shuffled_width(), 4096);
  VlmConfig tiny = load_vlm_config("tiny");
  EXPECT_EQ(tiny.tokens_per_tile(), 64);   // (224/14)² / 4
  EXPECT_EQ(tiny.llm.vocab_size, 2048);    // the tiny tokenizer's id count
  EXPECT_EQ(tiny.llm.heads % tiny.llm.kv_heads, 0);
  EXPECT_GT(tiny.llm.heads, tiny.llm.kv_heads);  // GQA kept
}

TEST(VlmConfig, TwoBillionTensorTableMatchesTheSpec) {
  std::vector<TensorSpec> tensors = checkpoint_tensors(load_vlm_config("internvl3-2b"));
  EXPECT_EQ(tensors.size(), 685u);
  EXPECT_EQ(by_name(tensors), internvl3_2b_tables());
  // §1's totals.
  EXPECT_EQ(parameter_count(load_vlm_config("internvl3-2b")), 2088957440);
  EXPECT_EQ(count_with_prefix(tensors, "vision_model."), 304012288);
  EXPECT_EQ(count_with_prefix(tensors, "mlp1."), 8662016);
  EXPECT_EQ(count_with_prefix(tensors, "language_model.model."), 1543311872);
  EXPECT_EQ(count_with_prefix(tensors, "language_model.lm_head."), 232971264);
}

TEST(VlmConfig, ConstructedModelHasExactlyTheComputedTensors) {
  VlmConfig config = load_vlm_config("tiny");
  InternVL model(config);
  Shapes constructed;
  int64_t total = 0;
  for (const auto& p : model->named_parameters()) {
    constructed[p.key()] = p.value().sizes().vec();
    total += p.value().numel();
  }
  std::vector<TensorSpec> computed = checkpoint_tensors(config);
  EXPECT_EQ(constructed.size(), computed.size());
  EXPECT_EQ(constructed, by_name(computed));
  EXPECT_EQ(total, parameter_count(config));
  EXPECT_TRUE(model->named_buffers().is_empty());  // §5.1: no buffers in the checkpoint
}

TEST(VlmConfig, ReadingIsStrict) {
  auto parse = [](const std::string& text) {
    ConfigReader reader(nlohmann::json::parse(text), "test.json");
    VlmConfig config;
    read_config(reader, config);
    return config;
  };
  EXPECT_EQ(parse(R"({"llm": {"hidden": 64, "heads": 4, "kv_heads": 2, "head_dim": 16}})").llm.hidden, 64);
  EXPECT_THROW(parse(R"({"llm": {"hiden": 64}})"), Error);                              // unknown key
  EXPECT_THROW(parse(R"({"vision": {"patch_size": 15}})"), Error);                      // 448 % 15
  EXPECT_THROW(parse(R"({"llm": {"heads": 12, "kv_heads": 5}})"), Error);               // GQA grouping
  EXPECT_THROW(parse(R"({"downsample_ratio": 0.3})"), Error);                           // not 1/n
  EXPECT_THROW(parse(R"({"llm": {"layers": 0}})"), Error);                              // range
  EXPECT_THROW(load_vlm_config("no-such-preset"), Error);
}
