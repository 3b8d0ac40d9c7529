#include "model/vlm/internvl.h"

#include <ATen/CPUGeneratorImpl.h>

#include "common/error.h"
#include "common/rng.h"
#include "model/vlm/projector.h"

namespace sgdrive::vlm {

InternVLImpl::InternVLImpl(const VlmConfig& config) : config_(config) {
  vision_model = register_module("vision_model", InternVisionModel(config.vision));
  mlp1 = register_module("mlp1", make_projector(config));
  language_model = register_module("language_model", Qwen2ForCausalLm(config.llm));
}

torch::Tensor InternVLImpl::encode_images(const torch::Tensor& pixel_values) {
  const int64_t size = config_.vision.image_size;
  require(pixel_values.dim() == 4 && pixel_values.size(1) == 3,
          "pixel_values must be [tiles, 3, {}, {}], got {}-D", size, size, pixel_values.dim());
  torch::Tensor out = vision_model(pixel_values);  // [N, 1 + patches, width], last layer (select_layer -1)
  const int64_t n = out.size(0), rows = pixel_values.size(2) / config_.vision.patch_size,
                columns = pixel_values.size(3) / config_.vision.patch_size;
  torch::Tensor patches = out.narrow(1, 1, rows * columns).reshape({n, rows, columns, out.size(2)});  // CLS dropped
  return mlp1->forward(pixel_shuffle_v2(patches, config_.shuffle_factor()));
}

torch::Tensor replace_token_rows(const torch::Tensor& embeddings, const torch::Tensor& input_ids, int64_t token_id,
                                 const torch::Tensor& rows) {
  const int64_t width = embeddings.size(-1);
  torch::Tensor slots = input_ids == token_id;
  const int64_t wanted = slots.sum().item<int64_t>();
  const int64_t given = rows.defined() ? rows.numel() / width : 0;
  require(!rows.defined() || rows.size(-1) == width, "replacement rows have width {}, the embeddings {}",
          rows.size(-1), width);
  require(wanted == given, "the prompt has {} slots of token {} but {} rows were given to fill them", wanted,
          token_id, given);
  if (wanted == 0) return embeddings;
  return embeddings.masked_scatter(slots.unsqueeze(-1), rows.reshape({given, width}).to(embeddings.scalar_type()));
}

torch::Tensor InternVLImpl::embed(const torch::Tensor& input_ids, const torch::Tensor& image_embeddings,
                                  int64_t image_context_id) {
  torch::Tensor ids = input_ids.to(torch::kLong);
  const int64_t vocab = config_.llm.vocab_size;
  require(ids.numel() == 0 || (ids.min().item<int64_t>() >= 0 && ids.max().item<int64_t>() < vocab),
          "token ids must lie in [0, {}) (llm.vocab_size)", vocab);
  torch::Tensor x = language_model->model->embed_tokens(ids);
  return replace_token_rows(x, ids, image_context_id, image_embeddings);
}

torch::Tensor InternVLImpl::prefill(const torch::Tensor& embeddings, const torch::Tensor& mask,
                                    const torch::Tensor& positions, KvCache* cache, const torch::Tensor& rows) {
  return language_model->model->forward(embeddings, mask, positions, cache, rows);
}

torch::Tensor InternVLImpl::logits(const torch::Tensor& hidden) { return language_model->lm_head(hidden); }

GenerationResult InternVLImpl::generate_greedy(const GenerationRequest& request) {
  torch::NoGradGuard no_grad;
  require(request.input_ids.dim() == 1 && request.input_ids.numel() > 0, "the prompt must be a non-empty 1-D id list");
  const auto device = language_model->lm_head->weight.device();
  torch::Tensor images = request.pixel_values.defined() ? encode_images(request.pixel_values.to(device)) : torch::Tensor();
  KvCache cache;
  const torch::Tensor hidden = prefill(embed(request.input_ids.to(device).unsqueeze(0), images, request.image_context_id), {}, {}, &cache);
  DecodeOptions options;
  options.max_new_tokens = request.max_new_tokens;
  options.stop_ids = request.stop_ids;
  return decode(hidden, cache, options);
}

GenerationResult InternVLImpl::decode(torch::Tensor hidden, KvCache& cache, const DecodeOptions& options) {
  torch::NoGradGuard no_grad;
  require(hidden.dim() == 3 && hidden.size(0) == 1, "decoding continues one sequence: hidden must be [1, L, d]");
  const auto device = language_model->lm_head->weight.device();
  const std::vector<int64_t>& stop_ids = options.stop_ids;
  GenerationResult result;
  std::vector<torch::Tensor> step_logits;
  for (int step = 0; step < options.max_new_tokens; ++step) {
    const torch::Tensor last = logits(hidden.select(1, hidden.size(1) - 1)).to(torch::kFloat)[0].cpu();  // [vocab]
    const int64_t token = options.choose ? options.choose(last) : last.argmax().item<int64_t>();
    if (options.keep_logits) step_logits.push_back(last);
    result.tokens.push_back(token);
    if (std::find(stop_ids.begin(), stop_ids.end(), token) != stop_ids.end()) break;
    if (options.keep_going && !options.keep_going(result.tokens)) break;
    const torch::Tensor x = embed(torch::tensor({token}, torch::TensorOptions(torch::kLong).device(device)).unsqueeze(0), {}, -1);
    hidden = prefill(x, {}, {}, &cache);
  }
  if (options.keep_logits)
    result.logits = step_logits.empty() ? torch::zeros({0, config_.llm.vocab_size}) : torch::stack(step_logits);
  return result;
}

namespace {

bool ends_with(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

void init_weights(torch::nn::Module& model, uint64_t seed) {
  torch::NoGradGuard no_grad;
  for (auto& item : model.named_parameters()) {
    torch::Tensor& p = item.value();
    const std::string& name = item.key();
    torch::Tensor value;
    if (p.dim() >= 2) {
      auto generator = at::make_generator<at::CPUGeneratorImpl>(derive_seed(seed, hash_string(name)));
      value = torch::empty(p.sizes(), torch::kFloat).normal_(0.0, 0.02, generator);
    } else if (ends_with(name, "bias")) {
      value = torch::zeros(p.sizes());
    } else if (ends_with(name, "ls1") || ends_with(name, "ls2")) {
      value = torch::full(p.sizes(), 0.1);
    } else {
      value = torch::ones(p.sizes());
    }
    p.copy_(value);
  }
}

}  // namespace sgdrive::vlm
