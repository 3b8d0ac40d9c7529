#include "model/vlm/vlm_config.h"

#include <cmath>

#include "common/presets.h"

namespace sgdrive::vlm {

int VlmConfig::shuffle_factor() const { return static_cast<int>(std::lround(1.0 / downsample_ratio)); }

int VlmConfig::shuffled_width() const { return vision.width * shuffle_factor() * shuffle_factor(); }

int VlmConfig::tokens_per_tile() const {
  int side = vision.grid() / shuffle_factor();
  return side * side;
}

void read_config(ConfigReader& r, VisionConfig& c) {
  r.get("image_size", c.image_size, 14, 4096);
  r.get("patch_size", c.patch_size, 1, 256);
  r.get("width", c.width, 1, 16384);
  r.get("layers", c.layers, 1, 256);
  r.get("heads", c.heads, 1, 256);
  r.get("mlp", c.mlp, 1, 65536);
  r.get("ln_eps", c.ln_eps, 0.0, 1.0);
  r.finish();
}

void read_config(ConfigReader& r, ProjectorConfig& c) {
  r.get("ln_eps", c.ln_eps, 0.0, 1.0);
  r.finish();
}

void read_config(ConfigReader& r, LlmConfig& c) {
  r.get("hidden", c.hidden, 1, 65536);
  r.get("layers", c.layers, 1, 512);
  r.get("heads", c.heads, 1, 512);
  r.get("kv_heads", c.kv_heads, 1, 512);
  r.get("head_dim", c.head_dim, 2, 1024);
  r.get("intermediate", c.intermediate, 1, 262144);
  r.get("rms_eps", c.rms_eps, 0.0, 1.0);
  r.get("rope_theta", c.rope_theta, 1.0, 1e12);
  r.get("vocab_size", c.vocab_size, 1, 10000000);
  r.get("max_positions", c.max_positions, 1, 10000000);
  r.finish();
}

void read_config(ConfigReader& r, VlmConfig& c) {
  r.get("name", c.name);
  r.section("vision", c.vision);
  r.get("downsample_ratio", c.downsample_ratio, 0.01, 1.0);
  r.section("projector", c.projector);
  r.section("llm", c.llm);
  r.finish();

  const std::string& at = r.where();
  const VisionConfig& v = c.vision;
  require(v.image_size % v.patch_size == 0, "{}: vision.image_size {} is not a multiple of vision.patch_size {}", at,
          v.image_size, v.patch_size);
  require(v.width % v.heads == 0, "{}: vision.width {} is not a multiple of vision.heads {}", at, v.width, v.heads);
  int s = c.shuffle_factor();
  require(std::abs(1.0 / c.downsample_ratio - s) < 1e-9,
          "{}: downsample_ratio {} must be 1/n for an integer n (pixel shuffle, internvl3.md §2.2)", at,
          c.downsample_ratio);
  require(v.grid() % s == 0, "{}: the {}×{} patch grid cannot be pixel-shuffled by downsample_ratio {}", at, v.grid(),
          v.grid(), c.downsample_ratio);
  const LlmConfig& l = c.llm;
  require(l.heads % l.kv_heads == 0, "{}: llm.heads {} is not a multiple of llm.kv_heads {}", at, l.heads, l.kv_heads);
  require(l.head_dim % 2 == 0, "{}: llm.head_dim {} must be even (rotate-half RoPE)", at, l.head_dim);
}

VlmConfig load_vlm_config(const std::string& name_or_path) {
  PresetJson source = load_preset_json("model", name_or_path, "model config");
  ConfigReader reader(std::move(source.json), source.where);
  VlmConfig config;
  read_config(reader, config);
  return config;
}

std::vector<std::string> builtin_vlm_configs() { return builtin_preset_names("model"); }

int64_t TensorSpec::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

namespace {

void add_linear(std::vector<TensorSpec>& out, const std::string& name, int64_t in, int64_t out_features, bool bias) {
  out.push_back({name + ".weight", {out_features, in}});
  if (bias) out.push_back({name + ".bias", {out_features}});
}

void add_layer_norm(std::vector<TensorSpec>& out, const std::string& name, int64_t width) {
  out.push_back({name + ".weight", {width}});
  out.push_back({name + ".bias", {width}});
}

void add_vision_tensors(std::vector<TensorSpec>& out, const VisionConfig& v) {
  const int64_t w = v.width, positions = int64_t(v.grid()) * v.grid() + 1;  // + CLS
  out.push_back({"vision_model.embeddings.class_embedding", {1, 1, w}});
  out.push_back({"vision_model.embeddings.position_embedding", {1, positions, w}});
  out.push_back({"vision_model.embeddings.patch_embedding.weight", {w, 3, v.patch_size, v.patch_size}});
  out.push_back({"vision_model.embeddings.patch_embedding.bias", {w}});
  for (int i = 0; i < v.layers; ++i) {
    std::string p = fmt::format("vision_model.encoder.layers.{}.", i);
    add_linear(out, p + "attn.qkv", w, 3 * w, true);
    add_linear(out, p + "attn.proj", w, w, true);
    add_linear(out, p + "mlp.fc1", w, v.mlp, true);
    add_linear(out, p + "mlp.fc2", v.mlp, w, true);
    add_layer_norm(out, p + "norm1", w);
    add_layer_norm(out, p + "norm2", w);
    out.push_back({p + "ls1", {w}});
    out.push_back({p + "ls2", {w}});
  }
}

void add_llm_tensors(std::vector<TensorSpec>& out, const LlmConfig& l) {
  const int64_t h = l.hidden, q = int64_t(l.heads) * l.head_dim, kv = int64_t(l.kv_heads) * l.head_dim;
  out.push_back({"language_model.model.embed_tokens.weight", {l.vocab_size, h}});
  for (int i = 0; i < l.layers; ++i) {
    std::string p = fmt::format("language_model.model.layers.{}.", i);
    add_linear(out, p + "self_attn.q_proj", h, q, true);
    add_linear(out, p + "self_attn.k_proj", h, kv, true);
    add_linear(out, p + "self_attn.v_proj", h, kv, true);
    add_linear(out, p + "self_attn.o_proj", q, h, false);
    add_linear(out, p + "mlp.gate_proj", h, l.intermediate, false);
    add_linear(out, p + "mlp.up_proj", h, l.intermediate, false);
    add_linear(out, p + "mlp.down_proj", l.intermediate, h, false);
    out.push_back({p + "input_layernorm.weight", {h}});
    out.push_back({p + "post_attention_layernorm.weight", {h}});
  }
  out.push_back({"language_model.model.norm.weight", {h}});
  out.push_back({"language_model.lm_head.weight", {l.vocab_size, h}});
}

}  // namespace

std::vector<TensorSpec> checkpoint_tensors(const VlmConfig& c) {
  std::vector<TensorSpec> out;
  add_vision_tensors(out, c.vision);
  add_layer_norm(out, "mlp1.0", c.shuffled_width());
  add_linear(out, "mlp1.1", c.shuffled_width(), c.llm.hidden, true);
  add_linear(out, "mlp1.3", c.llm.hidden, c.llm.hidden, true);
  add_llm_tensors(out, c.llm);
  return out;
}

int64_t parameter_count(const VlmConfig& config) {
  int64_t n = 0;
  for (const auto& t : checkpoint_tensors(config)) n += t.numel();
  return n;
}

}  // namespace sgdrive::vlm
