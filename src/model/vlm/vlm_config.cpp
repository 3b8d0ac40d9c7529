#include "model/vlm/vlm_config.h"

#include <cmath>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/config.h"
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
          "{}: downsample_ratio {} must be 1/n for an integer n (pixel shuffle, docs/reference/internvl3.md §2.2)", at,
          c.downsample_ratio);
  require(v.grid() % s == 0, "{}: the {}×{} patch grid cannot be pixel-shuffled by downsample_ratio {}", at, v.grid(),
          v.grid(), c.downsample_ratio);
  const LlmConfig& l = c.llm;
  require(l.heads % l.kv_heads == 0, "{}: llm.heads {} is not a multiple of llm.kv_heads {}", at, l.heads, l.kv_heads);
  require(l.head_dim % 2 == 0, "{}: llm.head_dim {} must be even (rotate-half RoPE)", at, l.head_dim);
}

namespace {

// A JSON object of a hub config.json, read key by key with errors naming the file and the key.
class HfConfig {
 public:
  HfConfig(const nlohmann::json& object, std::string where) : object_(object), where_(std::move(where)) {
    require(object_.is_object(), "{}: expected a JSON object", where_);
  }
  const nlohmann::json* find(const std::string& key) const {
    auto it = object_.find(key);
    return it == object_.end() || it->is_null() ? nullptr : &*it;
  }
  template <typename T>
  T get(const std::string& key) const {
    const nlohmann::json* v = find(key);
    require(v != nullptr, "{}: missing '{}'", where_, key);
    return json_to<T>(*v, where_, key);
  }
  template <typename T>
  T get(const std::string& key, T fallback) const {
    return find(key) ? get<T>(key) : fallback;
  }
  HfConfig section(const std::string& key) const { return HfConfig(get<nlohmann::json>(key), where_ + ": " + key); }
  // The first entry of `architectures`, or "" when absent.
  std::string architecture() const {
    const nlohmann::json* a = find("architectures");
    return a && a->is_array() && !a->empty() && (*a)[0].is_string() ? (*a)[0].get<std::string>() : "";
  }
  // `key` must equal `expected` (its default when absent) for this network.
  template <typename T>
  void expect(const std::string& key, const T& expected, const T& fallback, const char* why) const {
    const T value = get<T>(key, fallback);
    require(value == expected, "{}: {} = {} is not supported ({})", where_, key, nlohmann::json(value).dump(), why);
  }
  const std::string& where() const { return where_; }

 private:
  nlohmann::json object_;
  std::string where_;
};

}  // namespace

VlmConfig read_hf_vlm_config(const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / "config.json").string();
  require(std::filesystem::is_regular_file(path), "{}: no config.json (a Hugging Face model directory holds one)", dir);
  const HfConfig root(read_json_file(path), path);
  const std::string architecture = root.architecture();
  require(architecture == "InternVLChatModel", "{}: architecture '{}' is not supported (InternVLChatModel only)", path,
          architecture);
  root.expect("select_layer", -1, -1, "the features of the last ViT layer only, docs/reference/internvl3.md §2");
  root.expect<std::string>("ps_version", "v2", "v1", "pixel shuffle v2 only, docs/reference/internvl3.md §2.2");

  VlmConfig c;
  c.name = std::filesystem::path(dir).filename().string();
  if (c.name.empty()) c.name = std::filesystem::path(dir).parent_path().filename().string();
  const HfConfig vision = root.section("vision_config");
  vision.expect<std::string>("norm_type", "layer_norm", "rms_norm", "InternViT-300M's LayerNorm only");
  vision.expect("qk_normalization", false, true, "no QK norm in InternViT-300M");
  vision.expect("qkv_bias", true, false, "InternViT-300M's qkv has a bias");
  vision.expect<std::string>("hidden_act", "gelu", "gelu", "GELU only");
  vision.expect("num_channels", 3, 3, "RGB input");
  c.vision.image_size = root.get<int>("force_image_size", vision.get<int>("image_size"));
  c.vision.patch_size = vision.get<int>("patch_size");
  c.vision.width = vision.get<int>("hidden_size");
  c.vision.layers = vision.get<int>("num_hidden_layers");
  c.vision.heads = vision.get<int>("num_attention_heads");
  c.vision.mlp = vision.get<int>("intermediate_size");
  c.vision.ln_eps = vision.get<double>("layer_norm_eps", 1e-6);
  c.downsample_ratio = root.get<double>("downsample_ratio");
  c.projector.ln_eps = 1e-5;  // mlp1's nn.LayerNorm keeps torch's default eps (docs/reference/internvl3.md §2.3)

  const HfConfig llm = root.section("llm_config");
  const std::string llm_architecture = llm.architecture();
  require(llm_architecture == "Qwen2ForCausalLM", "{}: llm_config architecture '{}' is not supported (Qwen2ForCausalLM only)",
          path, llm_architecture);
  llm.expect<std::string>("hidden_act", "silu", "silu", "SwiGLU with SiLU only");
  c.llm.hidden = llm.get<int>("hidden_size");
  c.llm.layers = llm.get<int>("num_hidden_layers");
  c.llm.heads = llm.get<int>("num_attention_heads");
  c.llm.kv_heads = llm.get<int>("num_key_value_heads", c.llm.heads);
  require(c.llm.heads > 0 && c.llm.hidden % c.llm.heads == 0, "{}: llm_config hidden_size {} is not a multiple of "
          "num_attention_heads {}", path, c.llm.hidden, c.llm.heads);
  c.llm.head_dim = llm.get<int>("head_dim", c.llm.hidden / c.llm.heads);
  c.llm.intermediate = llm.get<int>("intermediate_size");
  c.llm.rms_eps = llm.get<double>("rms_norm_eps");
  c.llm.rope_theta = llm.get<double>("rope_theta");
  c.llm.vocab_size = llm.get<int>("vocab_size");
  c.llm.max_positions = llm.get<int>("max_position_embeddings");

  // The same range and consistency checks as a preset, through the preset reader.
  nlohmann::json as_preset = {
      {"name", c.name},
      {"vision", {{"image_size", c.vision.image_size}, {"patch_size", c.vision.patch_size}, {"width", c.vision.width},
                  {"layers", c.vision.layers}, {"heads", c.vision.heads}, {"mlp", c.vision.mlp},
                  {"ln_eps", c.vision.ln_eps}}},
      {"downsample_ratio", c.downsample_ratio},
      {"projector", {{"ln_eps", c.projector.ln_eps}}},
      {"llm", {{"hidden", c.llm.hidden}, {"layers", c.llm.layers}, {"heads", c.llm.heads}, {"kv_heads", c.llm.kv_heads},
               {"head_dim", c.llm.head_dim}, {"intermediate", c.llm.intermediate}, {"rms_eps", c.llm.rms_eps},
               {"rope_theta", c.llm.rope_theta}, {"vocab_size", c.llm.vocab_size},
               {"max_positions", c.llm.max_positions}}}};
  ConfigReader reader(std::move(as_preset), path);
  VlmConfig checked;
  read_config(reader, checked);
  return checked;
}

nlohmann::json hf_vlm_config_json(const VlmConfig& c) {
  const VisionConfig& v = c.vision;
  const LlmConfig& l = c.llm;
  return {{"architectures", {"InternVLChatModel"}},
          {"model_type", "internvl_chat"},
          {"downsample_ratio", c.downsample_ratio},
          {"force_image_size", v.image_size},
          {"ps_version", "v2"},
          {"select_layer", -1},
          {"template", "internvl2_5"},
          {"dynamic_image_size", true},
          {"use_thumbnail", true},
          {"min_dynamic_patch", 1},
          {"max_dynamic_patch", 12},
          {"torch_dtype", "bfloat16"},
          {"vision_config",
           {{"architectures", {"InternVisionModel"}}, {"model_type", "intern_vit_6b"}, {"hidden_size", v.width},
            {"image_size", v.image_size}, {"intermediate_size", v.mlp}, {"layer_norm_eps", v.ln_eps},
            {"norm_type", "layer_norm"}, {"num_attention_heads", v.heads}, {"num_hidden_layers", v.layers},
            {"patch_size", v.patch_size}, {"num_channels", 3}, {"hidden_act", "gelu"}, {"qk_normalization", false},
            {"qkv_bias", true}}},
          {"llm_config",
           {{"architectures", {"Qwen2ForCausalLM"}}, {"model_type", "qwen2"}, {"hidden_size", l.hidden},
            {"intermediate_size", l.intermediate}, {"num_attention_heads", l.heads}, {"num_key_value_heads", l.kv_heads},
            {"head_dim", l.head_dim}, {"num_hidden_layers", l.layers}, {"hidden_act", "silu"},
            {"rms_norm_eps", l.rms_eps}, {"rope_theta", l.rope_theta}, {"max_position_embeddings", l.max_positions},
            {"vocab_size", l.vocab_size}, {"tie_word_embeddings", false}}}};
}

VlmConfig load_vlm_config(const std::string& name_or_path) {
  if (std::filesystem::is_directory(name_or_path)) return read_hf_vlm_config(name_or_path);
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
