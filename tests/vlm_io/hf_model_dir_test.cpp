// A Hugging Face model directory end to end: config.json (InternVLChatConfig with the tiny preset's
// sizes) and model.safetensors written here, then `bench vlm --model DIR`'s path: sizes from the
// file, every tensor loaded.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "benchmarks/vlm_bench.h"
#include "model/vlm/internvl.h"
#include "model/vlm/weights.h"
#include "temp_dir.h"

using namespace sgdrive;
using namespace sgdrive::vlm;
using sgdrive::vlm::testing::TempDir;

namespace {

// The tiny preset's sizes in the layout of InternVL's config.json.
nlohmann::json hub_config(const VlmConfig& c) {
  return {{"architectures", {"InternVLChatModel"}}, {"downsample_ratio", c.downsample_ratio},
          {"force_image_size", c.vision.image_size}, {"ps_version", "v2"}, {"select_layer", -1},
          {"template", "internvl2_5"},
          {"vision_config", {{"hidden_size", c.vision.width}, {"image_size", c.vision.image_size},
                             {"intermediate_size", c.vision.mlp}, {"layer_norm_eps", c.vision.ln_eps},
                             {"norm_type", "layer_norm"}, {"num_attention_heads", c.vision.heads},
                             {"num_hidden_layers", c.vision.layers}, {"patch_size", c.vision.patch_size},
                             {"qk_normalization", false}, {"qkv_bias", true}}},
          {"llm_config", {{"architectures", {"Qwen2ForCausalLM"}}, {"hidden_size", c.llm.hidden},
                          {"intermediate_size", c.llm.intermediate}, {"max_position_embeddings", c.llm.max_positions},
                          {"num_attention_heads", c.llm.heads}, {"num_hidden_layers", c.llm.layers},
                          {"num_key_value_heads", c.llm.kv_heads}, {"head_dim", c.llm.head_dim},
                          {"rms_norm_eps", c.llm.rms_eps}, {"rope_theta", c.llm.rope_theta},
                          {"vocab_size", c.llm.vocab_size}}}};
}

TEST(HfModelDir, BenchLoadsEveryTensorOfTheDirectory) {
  TempDir dir("hf_model");
  const VlmConfig tiny = load_vlm_config("tiny");
  InternVL model(tiny);
  init_weights(*model, 3);
  save_weights(*model, dir.path(), torch::kFloat32);
  std::ofstream(dir.file("config.json")) << hub_config(tiny).dump(2);

  VlmBenchOptions o;
  o.model = dir.path();
  o.prefill_tokens = {8};
  o.out = dir.file("bench.json");
  ASSERT_EQ(run_vlm_bench(o), 0);
  const nlohmann::json report = nlohmann::json::parse(read_file(o.out));
  EXPECT_EQ(report["weights"]["tensors"].get<size_t>(), checkpoint_tensors(tiny).size());
  EXPECT_EQ(report["parameters"].get<int64_t>(), parameter_count(tiny));

  // A checkpoint that lacks a tensor the sizes call for fails by name.
  std::ofstream(dir.file("config.json")) << [&] {
    nlohmann::json c = hub_config(tiny);
    c["llm_config"]["num_hidden_layers"] = tiny.llm.layers + 1;
    return c.dump();
  }();
  try {
    run_vlm_bench(o);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("language_model.model.layers." + std::to_string(tiny.llm.layers)),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
