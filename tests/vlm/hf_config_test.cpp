// Hugging Face model directories: an InternVL3-2B-shaped config.json (InternVLChatConfig, the
// fields of InternVL's configuration_internvl_chat.py and configuration_intern_vit.py, with
// transformers' bookkeeping keys) gives the internvl3-2b preset's sizes; what the network does not
// implement is refused by name.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <functional>

#include "common/error.h"
#include "model/vlm/vlm_config.h"

using namespace sgdrive;
using namespace sgdrive::vlm;

namespace {

namespace fs = std::filesystem;

nlohmann::json internvl3_2b_config() {
  return nlohmann::json::parse(R"({
    "_commit_hash": null, "architectures": ["InternVLChatModel"], "auto_map": {"AutoConfig": "configuration_internvl_chat.InternVLChatConfig"},
    "downsample_ratio": 0.5, "dynamic_image_size": true, "force_image_size": 448, "max_dynamic_patch": 12,
    "min_dynamic_patch": 1, "model_type": "internvl_chat", "ps_version": "v2", "select_layer": -1,
    "template": "internvl2_5", "torch_dtype": "bfloat16", "use_backbone_lora": 0, "use_llm_lora": 0,
    "use_thumbnail": true,
    "llm_config": {"architectures": ["Qwen2ForCausalLM"], "hidden_act": "silu", "hidden_size": 1536,
                   "intermediate_size": 8960, "max_position_embeddings": 32768, "model_type": "qwen2",
                   "num_attention_heads": 12, "num_hidden_layers": 28, "num_key_value_heads": 2,
                   "rms_norm_eps": 1e-06, "rope_scaling": {"factor": 2.0, "rope_type": "dynamic", "type": "dynamic"},
                   "rope_theta": 1000000.0, "tie_word_embeddings": false, "torch_dtype": "bfloat16",
                   "use_sliding_window": false, "vocab_size": 151674, "bos_token_id": 151643, "eos_token_id": 151643},
    "vision_config": {"architectures": ["InternVisionModel"], "attention_dropout": 0.0, "drop_path_rate": 0.1,
                      "dropout": 0.0, "hidden_act": "gelu", "hidden_size": 1024, "image_size": 448,
                      "initializer_factor": 0.1, "initializer_range": 1e-10, "intermediate_size": 4096,
                      "layer_norm_eps": 1e-06, "model_type": "intern_vit_6b", "norm_type": "layer_norm",
                      "num_attention_heads": 16, "num_channels": 3, "num_hidden_layers": 24,
                      "patch_size": 14, "qk_normalization": false, "qkv_bias": true, "use_flash_attn": true}
  })");
}

fs::path write_model_dir(const std::string& name, const nlohmann::json& config) {
  const fs::path dir = fs::temp_directory_path() / ("sgdrive-hf-" + std::to_string(::getpid())) / name;
  fs::create_directories(dir);
  std::ofstream(dir / "config.json") << config.dump(2);
  return dir;
}

TEST(HfConfig, InternVL3TwoBillionGivesThePresetSizes) {
  const VlmConfig a = load_vlm_config(write_model_dir("InternVL3-2B", internvl3_2b_config()).string());
  const VlmConfig b = load_vlm_config("internvl3-2b");
  EXPECT_EQ(a.name, "InternVL3-2B");
  EXPECT_EQ(a.vision.image_size, b.vision.image_size);
  EXPECT_EQ(a.vision.patch_size, b.vision.patch_size);
  EXPECT_EQ(a.vision.width, b.vision.width);
  EXPECT_EQ(a.vision.layers, b.vision.layers);
  EXPECT_EQ(a.vision.heads, b.vision.heads);
  EXPECT_EQ(a.vision.mlp, b.vision.mlp);
  EXPECT_EQ(a.vision.ln_eps, b.vision.ln_eps);
  EXPECT_EQ(a.downsample_ratio, b.downsample_ratio);
  EXPECT_EQ(a.projector.ln_eps, b.projector.ln_eps);
  EXPECT_EQ(a.llm.hidden, b.llm.hidden);
  EXPECT_EQ(a.llm.layers, b.llm.layers);
  EXPECT_EQ(a.llm.heads, b.llm.heads);
  EXPECT_EQ(a.llm.kv_heads, b.llm.kv_heads);
  EXPECT_EQ(a.llm.head_dim, b.llm.head_dim);
  EXPECT_EQ(a.llm.intermediate, b.llm.intermediate);
  EXPECT_EQ(a.llm.rms_eps, b.llm.rms_eps);
  EXPECT_EQ(a.llm.rope_theta, b.llm.rope_theta);
  EXPECT_EQ(a.llm.vocab_size, b.llm.vocab_size);
  EXPECT_EQ(a.llm.max_positions, b.llm.max_positions);
  EXPECT_EQ(parameter_count(a), parameter_count(b));
}

TEST(HfConfig, SizesComeFromTheFile) {
  nlohmann::json c = internvl3_2b_config();
  c["llm_config"]["num_hidden_layers"] = 2;
  c["llm_config"]["hidden_size"] = 64;
  c["llm_config"]["num_attention_heads"] = 4;
  c["llm_config"].erase("num_key_value_heads");  // Qwen2's default: as many as the query heads
  c["vision_config"]["num_hidden_layers"] = 3;
  c.erase("force_image_size");
  c["vision_config"]["image_size"] = 224;
  const VlmConfig a = load_vlm_config(write_model_dir("small", c).string());
  EXPECT_EQ(a.llm.layers, 2);
  EXPECT_EQ(a.llm.head_dim, 16);
  EXPECT_EQ(a.llm.kv_heads, 4);
  EXPECT_EQ(a.vision.layers, 3);
  EXPECT_EQ(a.vision.image_size, 224);
}

TEST(HfConfig, WhatTheNetworkLacksIsRefusedByName) {
  struct Case {
    const char* name;
    std::function<void(nlohmann::json&)> change;
    const char* message;
  };
  const Case cases[] = {
      {"arch", [](auto& c) { c["architectures"] = {"InternLM2ForCausalLM"}; }, "architecture 'InternLM2ForCausalLM'"},
      {"llm", [](auto& c) { c["llm_config"]["architectures"] = {"InternLM2ForCausalLM"}; }, "llm_config architecture"},
      {"norm", [](auto& c) { c["vision_config"]["norm_type"] = "rms_norm"; }, "norm_type = \"rms_norm\""},
      {"qk", [](auto& c) { c["vision_config"].erase("qk_normalization"); }, "qk_normalization = true"},
      {"layer", [](auto& c) { c["select_layer"] = -4; }, "select_layer = -4"},
      {"shuffle", [](auto& c) { c.erase("ps_version"); }, "ps_version = \"v1\""},
      {"missing", [](auto& c) { c["llm_config"].erase("rope_theta"); }, "llm_config: missing 'rope_theta'"},
      {"type", [](auto& c) { c["vision_config"]["hidden_size"] = "big"; }, "field 'hidden_size' must be an integer"},
      {"range", [](auto& c) { c["vision_config"]["patch_size"] = 15; }, "not a multiple"},
  };
  for (const Case& k : cases) {
    nlohmann::json c = internvl3_2b_config();
    k.change(c);
    const fs::path dir = write_model_dir(k.name, c);
    try {
      load_vlm_config(dir.string());
      ADD_FAILURE() << k.name << ": no error";
    } catch (const Error& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find((dir / "config.json").string()), std::string::npos) << message;
      EXPECT_NE(message.find(k.message), std::string::npos) << k.name << ": " << message;
    }
  }
  EXPECT_THROW(load_vlm_config(fs::temp_directory_path().string()), Error);  // a folder without config.json
  fs::remove_all(fs::temp_directory_path() / ("sgdrive-hf-" + std::to_string(::getpid())));
}

}  // namespace
