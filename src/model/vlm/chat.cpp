#include "model/vlm/chat.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/error.h"
#include "common/image.h"
#include "model/vlm/safetensors.h"
#include "model/vlm/weights.h"
#include "text/chat_template.h"

namespace sgdrive::vlm {
namespace {

constexpr char kTurnEnd[] = "<|im_end|>";         // internvl2_5's separator: chat()'s eos (§7)
constexpr char kImageContext[] = "<IMG_CONTEXT>";  // the rows the image embeddings replace (§4.4)
constexpr char kReplacement[] = "\xEF\xBF\xBD";    // U+FFFD: what decode makes of an unfinished character

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// InternVLChatModel.__init__: a `system_message` in config.json replaces the template's.
std::string system_message(const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / "config.json").string();
  const nlohmann::json config = read_json_file(path);
  if (!config.contains("system_message") || config["system_message"].is_null()) return internvl_system_prompt();
  require(config["system_message"].is_string(), "{}: system_message must be a string", path);
  return config["system_message"].get<std::string>();
}

// Text of `text` past `printed` bytes that ends on a whole character: trailing U+FFFD may be the
// start of a character whose remaining bytes are still to come.
std::string complete_suffix(const std::string& text, size_t printed) {
  size_t end = text.size();
  while (end >= printed + 3 && text.compare(end - 3, 3, kReplacement) == 0) end -= 3;
  return end > printed ? text.substr(printed, end - printed) : std::string();
}

}  // namespace

ChatModel load_chat_model(const std::string& dir, torch::ScalarType dtype) {
  ChatModel model{read_hf_vlm_config(dir), nullptr, load_model_tokenizer(dir), system_message(dir)};
  require(model.tokenizer.tokenizer.vocab_size() <= model.config.llm.vocab_size,
          "{}: the tokenizer has {} ids, more than the LLM's vocab_size {}", dir,
          model.tokenizer.tokenizer.vocab_size(), model.config.llm.vocab_size);
  model.network = InternVL(model.config);
  model.network->to(dtype);  // before loading: bf16 weights are never widened
  load_weights(*model.network, Checkpoint::open(dir));
  model.network->eval();
  return model;
}

int64_t sample_token(const torch::Tensor& logits, double temperature, int top_k, double top_p,
                     torch::Generator& generator) {
  require(temperature > 0, "sampling needs a positive temperature, got {}", temperature);
  require(top_p > 0 && top_p <= 1, "top_p must lie in (0, 1], got {}", top_p);
  torch::Tensor scores = logits.to(torch::kFloat) / temperature;
  const double neg_inf = -std::numeric_limits<double>::infinity();
  if (top_k > 0 && top_k < scores.size(0)) {  // TopKLogitsWarper: ties with the k-th stay
    const torch::Tensor kth = std::get<0>(scores.topk(top_k)).select(0, top_k - 1);
    scores = scores.masked_fill(scores < kth, neg_inf);
  }
  if (top_p < 1) {  // TopPLogitsWarper: drop the low tail whose mass is at most 1 - top_p
    const auto [sorted, order] = scores.sort(0, /*descending=*/false);
    torch::Tensor drop = sorted.softmax(0).cumsum(0) <= (1 - top_p);
    drop.index_put_({-1}, false);  // min_tokens_to_keep = 1
    scores = scores.masked_fill(drop.scatter(0, order, drop), neg_inf);
  }
  return torch::multinomial(scores.softmax(0), 1, false, generator).item<int64_t>();
}

ChatReply chat(ChatModel& model, const ChatRequest& request, const std::function<void(const std::string&)>& stream) {
  torch::NoGradGuard no_grad;
  require(request.max_new_tokens > 0, "max_new_tokens must be positive, got {}", request.max_new_tokens);
  require(request.max_tiles >= 1, "max_tiles must be at least 1, got {}", request.max_tiles);
  const Tokenizer& tokenizer = model.tokenizer.tokenizer;
  const std::string where = "the chat template";
  ChatReply reply;

  // §6: every image's tiles, in prompt order, then §7's prompt with their <IMG_CONTEXT> runs.
  const TilingConfig tiling{model.config.vision.image_size, 1, request.max_tiles, true};
  ChatPrompt prompt;
  prompt.system = model.system_message;
  prompt.question = request.question;
  std::vector<torch::Tensor> tiles;
  for (const std::string& file : request.images) {
    tiles.push_back(pixel_values(read_image(file), tiling));
    prompt.image_tiles.push_back(int(tiles.back().size(0)));
    reply.tiles += prompt.image_tiles.back();
  }
  reply.prompt_ids = tokenizer.encode(build_chat_prompt(prompt, model.config.tokens_per_tile()));

  const torch::Tensor weight = model.network->language_model->lm_head->weight;
  auto start = std::chrono::steady_clock::now();
  torch::Tensor images;
  if (!tiles.empty()) images = model.network->encode_images(torch::cat(tiles).to(weight.device(), weight.scalar_type()));
  reply.vision_seconds = seconds_since(start);

  start = std::chrono::steady_clock::now();
  const torch::Tensor ids = torch::tensor(std::vector<int64_t>(reply.prompt_ids.begin(), reply.prompt_ids.end()));
  KvCache cache;
  const torch::Tensor hidden = model.network->prefill(
      model.network->embed(ids.to(weight.device()).unsqueeze(0), images, required_token_id(tokenizer, kImageContext, where)),
      {}, {}, &cache);
  reply.prefill_seconds = seconds_since(start);

  DecodeOptions decode;
  decode.max_new_tokens = request.max_new_tokens;
  decode.keep_logits = false;
  decode.stop_ids = {required_token_id(tokenizer, kTurnEnd, where)};
  for (int32_t id : model.tokenizer.generation_eos_ids) decode.stop_ids.push_back(id);
  torch::Generator generator = at::detail::createCPUGenerator(request.seed);
  if (request.temperature > 0)
    decode.choose = [&](const torch::Tensor& logits) {
      return sample_token(logits, request.temperature, request.top_k, request.top_p, generator);
    };
  size_t printed = 0;
  auto text_of = [&](const std::vector<int64_t>& tokens) {
    std::vector<int32_t> shown;
    for (int64_t t : tokens)
      if (std::find(decode.stop_ids.begin(), decode.stop_ids.end(), t) == decode.stop_ids.end()) shown.push_back(int32_t(t));
    return tokenizer.decode(shown, /*skip_special_tokens=*/true);
  };
  if (stream)
    decode.keep_going = [&](const std::vector<int64_t>& tokens) {
      const std::string piece = complete_suffix(text_of(tokens), printed);
      if (!piece.empty()) stream(piece);
      printed += piece.size();
      return true;
    };
  start = std::chrono::steady_clock::now();
  reply.tokens = model.network->decode(hidden, cache, decode).tokens;
  reply.decode_seconds = seconds_since(start);
  reply.text = text_of(reply.tokens);
  if (stream && reply.text.size() > printed) stream(reply.text.substr(printed));
  return reply;
}

}  // namespace sgdrive::vlm
