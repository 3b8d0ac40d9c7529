#include "model/vlm/weights.h"

#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <map>

#include "common/error.h"

namespace sgdrive::vlm {
namespace {

constexpr char kLmHead[] = "language_model.lm_head.weight";
constexpr char kEmbedding[] = "language_model.model.embed_tokens.weight";
constexpr size_t kMaxNamesShown = 20;

// §5.5: name fragments of the converted `-hf` vision tower and projector, and their originals.
const std::pair<std::string, std::string> kHfRenames[] = {
    {"vision_tower.", "vision_model."},
    {".cls_token", ".class_embedding"},
    {".position_embeddings", ".position_embedding"},
    {".patch_embeddings.projection.", ".patch_embedding."},
    {".encoder.layer.", ".encoder.layers."},
    {".lambda_1", ".ls1"},
    {".lambda_2", ".ls2"},
    {".attention.projection_layer.", ".attn.proj."},
    {".layernorm_before.", ".norm1."},
    {".layernorm_after.", ".norm2."},
    {"multi_modal_projector.layer_norm.", "mlp1.0."},
    {"multi_modal_projector.linear_1.", "mlp1.1."},
    {"multi_modal_projector.linear_2.", "mlp1.3."},
};

std::string shape_text(const std::vector<int64_t>& shape) { return fmt::format("[{}]", fmt::join(shape, ", ")); }

}  // namespace

std::string LoadReport::describe() const {
  std::vector<std::string> parts;
  size_t shown = 0, hidden = 0;
  auto list = [&](const char* what, const std::vector<std::string>& names) {
    if (names.empty()) return;
    std::vector<std::string> listed;
    for (const std::string& name : names) {
      if (shown < kMaxNamesShown) {
        listed.push_back(name);
        ++shown;
      } else {
        ++hidden;
      }
    }
    parts.push_back(fmt::format("{} {}{}{}", names.size(), what, listed.empty() ? "" : ": ", fmt::join(listed, ", ")));
  };
  list("missing", missing);
  list("unexpected", unexpected);
  list("mis-shaped", mis_shaped);
  if (parts.empty()) return "all tensors match";
  return fmt::format("{}{}", fmt::join(parts, "; "), hidden > 0 ? fmt::format(" (and {} more)", hidden) : "");
}

torch::ScalarType parse_dtype(const std::string& name) {
  if (name == "float32") return torch::kFloat;
  if (name == "bfloat16") return torch::kBFloat16;
  fail("--dtype '{}': expected float32 or bfloat16", name);
}

HfNameMap original_names(const std::vector<std::string>& names) {
  auto starts = [](const std::string& s, const std::string& prefix) {
    return s.compare(0, prefix.size(), prefix) == 0;
  };
  const bool converted = std::any_of(names.begin(), names.end(), [&](const std::string& n) {
    return starts(n, "vision_tower.") || starts(n, "multi_modal_projector.") || starts(n, "model.") ||
           n == "lm_head.weight";
  });
  HfNameMap out;
  for (const std::string& name : names) {
    if (!converted) {
      out[name] = {name};
      continue;
    }
    std::string n = starts(name, "model.") ? name.substr(6) : name;  // newer transformers' level
    if (n == "lm_head.weight") n = "language_model.lm_head.weight";
    if (starts(n, "language_model.") && !starts(n, "language_model.model.") && !starts(n, "language_model.lm_head."))
      n.insert(15, "model.");  // model.language_model.layers… holds the bare Qwen2Model
    size_t slot = 0;           // q, k, v: their place in the fused qkv (§5.2 row order)
    if (starts(n, "vision_tower.") || starts(n, "multi_modal_projector.")) {
      for (const auto& [from, to] : kHfRenames)
        if (size_t at = n.find(from); at != std::string::npos) n.replace(at, from.size(), to);
      for (size_t i = 0; i < 3; ++i) {
        const std::string split = std::string(".attention.") + "qkv"[i] + "_proj.";
        if (size_t at = n.find(split); at != std::string::npos) {
          n.replace(at, split.size(), ".attn.qkv.");
          slot = i;
        }
      }
      if (size_t at = n.find(".attention."); at != std::string::npos) n.replace(at, 11, ".attn.");
    }
    std::vector<std::string>& parts = out[n];
    if (parts.size() <= slot) parts.resize(slot + 1);
    parts[slot] = name;
  }
  for (auto& [name, parts] : out)  // a q/k/v that is absent leaves a hole: drop it
    parts.erase(std::remove(parts.begin(), parts.end(), std::string()), parts.end());
  return out;
}

LoadReport load_weights(torch::nn::Module& module, const Checkpoint& checkpoint, const LoadOptions& options) {
  std::map<std::string, torch::Tensor> params, buffers;
  for (const auto& item : module.named_parameters()) params[item.key()] = item.value();
  for (const auto& item : module.named_buffers()) buffers[item.key()] = item.value();
  auto find = [&](const std::string& name) -> const torch::Tensor* {
    if (auto it = params.find(name); it != params.end()) return &it->second;
    if (auto it = buffers.find(name); it != buffers.end()) return &it->second;
    return nullptr;
  };
  const HfNameMap sources = original_names(checkpoint.names());

  LoadReport report;
  struct Copy {
    std::string name;                // the module's
    std::vector<std::string> parts;  // the checkpoint's, stacked along dim 0
    int64_t rows;                    // how many leading rows of the module's tensor they fill
  };
  std::vector<Copy> copies;
  auto match = [&](const std::string& name, const torch::Tensor& target, const std::vector<std::string>& parts) {
    std::vector<int64_t> shape = checkpoint.entry(parts[0]).shape;
    bool stackable = true;
    for (size_t i = 1; i < parts.size(); ++i) {  // split q/k/v rows stack along dim 0
      const std::vector<int64_t>& next = checkpoint.entry(parts[i]).shape;
      stackable = stackable && !shape.empty() && next.size() == shape.size() &&
                  std::equal(next.begin() + 1, next.end(), shape.begin() + 1);
      if (stackable) shape[0] += next[0];
    }
    const std::vector<int64_t> module_shape = target.sizes().vec();
    const bool vocabulary = name == kEmbedding || name == kLmHead;
    const bool fewer_rows = shape.size() == 2 && module_shape.size() == 2 && shape[1] == module_shape[1] &&
                            shape[0] < module_shape[0];
    if (stackable && shape == module_shape) {
      copies.push_back({name, parts, shape.empty() ? 0 : shape[0]});
    } else if (stackable && options.grow_vocabulary && vocabulary && fewer_rows) {
      report.grown.push_back(fmt::format("{}: rows {} → {}", name, shape[0], module_shape[0]));
      copies.push_back({name, parts, shape[0]});
    } else {
      report.mis_shaped.push_back(fmt::format("{}: checkpoint {}, module {}", fmt::join(parts, " + "),
                                              shape_text(shape), shape_text(module_shape)));
    }
  };
  for (const auto& [name, parts] : sources) {
    if (const torch::Tensor* target = find(name)) {
      match(name, *target, parts);
    } else {
      report.unexpected.insert(report.unexpected.end(), parts.begin(), parts.end());
    }
  }
  for (const auto& [name, target] : params) {
    if (sources.count(name)) continue;
    if (name == kLmHead && sources.count(kEmbedding)) {
      report.lm_head_from_embedding = true;
      match(name, target, sources.at(kEmbedding));
    } else {
      report.missing.push_back(name);
    }
  }

  if (options.strict && !(options.ignore_unexpected ? report.sufficient() : report.complete()))
    fail("{}: checkpoint does not match the model: {}", checkpoint.path(), report.describe());
  if (report.lm_head_from_embedding)
    spdlog::warn("{}: no {}; using {} as the output head (docs/reference/internvl3.md §5.4)", checkpoint.path(), kLmHead, kEmbedding);

  torch::NoGradGuard no_grad;
  for (const Copy& copy : copies) {
    std::vector<torch::Tensor> pieces;
    for (const std::string& part : copy.parts) pieces.push_back(checkpoint.read(part));
    torch::Tensor target = *find(copy.name);
    const bool whole = target.dim() == 0 || copy.rows == target.size(0);
    torch::Tensor loaded = whole ? target : target.narrow(0, 0, copy.rows);
    loaded.copy_(pieces.size() == 1 ? pieces[0] : torch::cat(pieces, 0));  // converts dtype
    if (!whole && copy.name == kLmHead)  // new tokens' output rows: the mean of the loaded ones
      target.narrow(0, copy.rows, target.size(0) - copy.rows).copy_(loaded.mean(0, true).expand({target.size(0) - copy.rows, -1}));
    report.loaded.insert(report.loaded.end(), copy.parts.begin(), copy.parts.end());
  }
  return report;
}

TensorMap module_tensors(const torch::nn::Module& module, torch::ScalarType dtype) {
  TensorMap out;
  for (const auto& item : module.named_parameters()) out[item.key()] = item.value().detach().to(torch::kCPU, dtype);
  return out;
}

std::string save_weights(const torch::nn::Module& module, const std::string& folder, torch::ScalarType dtype,
                         uint64_t max_shard_bytes) {
  return write_checkpoint(folder, module_tensors(module, dtype), max_shard_bytes, {{"format", "pt"}});
}

}  // namespace sgdrive::vlm
