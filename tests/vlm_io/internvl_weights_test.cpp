// A random tiny InternVL saved in bf16 under the real checkpoint names and loaded into a fresh
// model computes exactly what the original computes with its weights rounded to bf16.
#include <gtest/gtest.h>

#include "model/vlm/internvl.h"
#include "model/vlm/weights.h"
#include "temp_dir.h"

namespace sgdrive::vlm {
namespace {

using testing::TempDir;

// The §5 naming rule written out: module path + .weight/.bias, bare parameters unsuffixed.
std::vector<std::string> section5_names(int vision_layers, int llm_layers) {
  std::vector<std::string> names = {
      "vision_model.embeddings.class_embedding", "vision_model.embeddings.position_embedding",
      "vision_model.embeddings.patch_embedding.weight", "vision_model.embeddings.patch_embedding.bias"};
  for (int i = 0; i < vision_layers; ++i)
    for (const char* leaf :
         {"attn.qkv.weight", "attn.qkv.bias", "attn.proj.weight", "attn.proj.bias", "mlp.fc1.weight", "mlp.fc1.bias",
          "mlp.fc2.weight", "mlp.fc2.bias", "norm1.weight", "norm1.bias", "norm2.weight", "norm2.bias", "ls1", "ls2"})
      names.push_back("vision_model.encoder.layers." + std::to_string(i) + "." + leaf);
  for (const char* leaf : {"mlp1.0.weight", "mlp1.0.bias", "mlp1.1.weight", "mlp1.1.bias", "mlp1.3.weight",
                           "mlp1.3.bias", "language_model.model.embed_tokens.weight",
                           "language_model.model.norm.weight", "language_model.lm_head.weight"})
    names.push_back(leaf);
  for (int i = 0; i < llm_layers; ++i)
    for (const char* leaf :
         {"self_attn.q_proj.weight", "self_attn.q_proj.bias", "self_attn.k_proj.weight", "self_attn.k_proj.bias",
          "self_attn.v_proj.weight", "self_attn.v_proj.bias", "self_attn.o_proj.weight", "mlp.gate_proj.weight",
          "mlp.up_proj.weight", "mlp.down_proj.weight", "input_layernorm.weight", "post_attention_layernorm.weight"})
      names.push_back("language_model.model.layers." + std::to_string(i) + "." + leaf);
  std::sort(names.begin(), names.end());
  return names;
}

// Image tile → embeddings → one prompt with the image rows → logits.
torch::Tensor run(InternVL& model, const torch::Tensor& pixels) {
  torch::NoGradGuard no_grad;
  const VlmConfig& c = model->config();
  const int64_t context_id = c.llm.vocab_size - 1;
  std::vector<int64_t> ids = {1, 2, 3};
  ids.insert(ids.end(), c.tokens_per_tile(), context_id);
  for (int64_t id : {4, 5, 6}) ids.push_back(id);
  torch::Tensor input_ids = torch::tensor(ids).unsqueeze(0);
  torch::Tensor x = model->embed(input_ids, model->encode_images(pixels), context_id);
  return model->logits(model->prefill(x));
}

TEST(InternVLWeights, Bf16SaveLoadReproducesTheRoundedModel) {
  TempDir dir("internvl");
  const VlmConfig config = load_vlm_config("tiny");
  InternVL original(config);
  init_weights(*original, 7);
  const std::string path = save_weights(*original, dir.path(), torch::kBFloat16);

  Checkpoint ckpt = Checkpoint::open(path);
  EXPECT_EQ(ckpt.names(), section5_names(config.vision.layers, config.llm.layers));
  for (const std::string& name : ckpt.names()) EXPECT_EQ(ckpt.entry(name).dtype, StDtype::BF16) << name;

  InternVL loaded(config);
  init_weights(*loaded, 8);
  LoadReport report = load_weights(*loaded, ckpt);
  EXPECT_TRUE(report.complete()) << report.describe();
  EXPECT_EQ(report.loaded.size(), ckpt.names().size());

  {  // The original, converted to bf16 in memory (and back, to compute in float32 as `loaded`).
    torch::NoGradGuard no_grad;
    for (auto& p : original->parameters()) p.copy_(p.to(torch::kBFloat16));
  }
  const int s = config.vision.image_size;
  torch::Tensor pixels = torch::randn({1, 3, s, s}, torch::Generator(at::detail::createCPUGenerator(3)));
  torch::Tensor expected = run(original, pixels);
  torch::Tensor got = run(loaded, pixels);
  EXPECT_EQ(got.sizes(), expected.sizes());
  EXPECT_TRUE(torch::equal(got, expected));
}

// §5.5 forward: an original name as the newer transformers converter writes it, segment by
// segment (attn.qkv is handled by the caller).
std::string hf_name(const std::string& original) {
  std::vector<std::string> segments;
  for (size_t begin = 0, end; begin <= original.size(); begin = end + 1) {
    end = std::min(original.find('.', begin), original.size());
    segments.push_back(original.substr(begin, end - begin));
  }
  const std::map<std::string, std::string> vision = {{"vision_model", "vision_tower"},
                                                     {"layers", "layer"},
                                                     {"class_embedding", "cls_token"},
                                                     {"position_embedding", "position_embeddings"},
                                                     {"patch_embedding", "patch_embeddings.projection"},
                                                     {"ls1", "lambda_1"},
                                                     {"ls2", "lambda_2"},
                                                     {"norm1", "layernorm_before"},
                                                     {"norm2", "layernorm_after"},
                                                     {"attn", "attention"},
                                                     {"proj", "projection_layer"}};
  const std::map<std::string, std::string> projector = {{"0", "layer_norm"}, {"1", "linear_1"}, {"3", "linear_2"}};
  std::string out;
  if (segments[0] == "language_model")
    return segments[1] == "lm_head" ? "lm_head.weight" : "model.language_model." + original.substr(21);
  for (size_t i = 0; i < segments.size(); ++i) {
    std::string s = segments[i];
    if (segments[0] == "mlp1")
      s = i == 0 ? "multi_modal_projector" : (i == 1 ? projector.at(s) : s);
    else if (vision.count(s))
      s = vision.at(s);
    out += (i ? "." : "") + s;
  }
  return "model." + out;
}

TEST(InternVLWeights, LoadsTheConvertedHfNaming) {
  TempDir dir("internvl_hf");
  const VlmConfig config = load_vlm_config("tiny");
  InternVL original(config);
  init_weights(*original, 11);
  TensorMap hf;
  for (const auto& [name, t] : module_tensors(*original, torch::kFloat32)) {
    const size_t qkv = name.find(".attn.qkv.");
    if (qkv == std::string::npos) {
      hf[hf_name(name)] = t;
      continue;
    }
    std::vector<torch::Tensor> rows = t.chunk(3, 0);  // Q, K, V blocks (§5.2)
    const std::string prefix = hf_name(name.substr(0, qkv)), leaf = name.substr(qkv + 10);
    for (int i = 0; i < 3; ++i) hf[prefix + ".attention." + "qkv"[i] + "_proj." + leaf] = rows[i].clone();
  }
  EXPECT_EQ(hf.count("model.vision_tower.encoder.layer.1.attention.k_proj.bias"), 1u);
  EXPECT_EQ(hf.count("model.language_model.layers.0.self_attn.q_proj.weight"), 1u);
  write_safetensors(dir.file("hf.safetensors"), hf);

  InternVL loaded(config);
  init_weights(*loaded, 12);
  LoadReport report = load_weights(*loaded, Checkpoint::open(dir.file("hf.safetensors")));
  EXPECT_TRUE(report.complete()) << report.describe();
  EXPECT_EQ(report.loaded.size(), hf.size());
  const TensorMap want = module_tensors(*original, torch::kFloat32);
  const TensorMap got = module_tensors(*loaded, torch::kFloat32);
  for (const auto& [name, t] : want) EXPECT_TRUE(torch::equal(got.at(name), t)) << name;
}

}  // namespace
}  // namespace sgdrive::vlm
