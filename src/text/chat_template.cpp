#include "text/chat_template.h"

#include "common/error.h"

namespace sgdrive {
namespace {

const std::string kImagePlaceholder = "<image>";
const std::string kTurnEnd = "<|im_end|>\n";  // MPT-style separator of internvl2_5
const std::string kUser = "<|im_start|>user\n";
const std::string kAssistant = "<|im_start|>assistant\n";

}  // namespace

const std::string& internvl_system_prompt() {
  // "·" is U+00B7, the commas are U+FF0C, the final stop U+3002 (§7).
  static const std::string prompt =
      "你是书生·万象，英文名是InternVL，是由上海人工智能实验室、清华大学及多家合作单位联合开发的多模态大语言模型。";
  return prompt;
}

std::string image_token_block(int context_tokens) {
  require(context_tokens >= 0, "image block: negative token count {}", context_tokens);
  std::string block = "<img>";
  block.reserve(block.size() + 13 * size_t(context_tokens) + 6);
  for (int i = 0; i < context_tokens; ++i) block += "<IMG_CONTEXT>";
  return block + "</img>";
}

std::string build_chat_prompt(const ChatPrompt& prompt, int tokens_per_tile) {
  require(tokens_per_tile > 0, "chat prompt: tokens_per_tile must be positive, got {}", tokens_per_tile);
  std::string question = prompt.question;
  if (prompt.history.empty() && !prompt.image_tiles.empty() && question.find(kImagePlaceholder) == std::string::npos)
    question = kImagePlaceholder + "\n" + question;

  std::string text = "<|im_start|>system\n" + prompt.system + kTurnEnd;
  for (const ChatExchange& turn : prompt.history) text += kUser + turn.question + kTurnEnd + kAssistant + turn.answer + kTurnEnd;
  text += kUser + question + kTurnEnd + kAssistant;

  // Replace placeholders in order, each search starting after the previous block so that text
  // inside a block is never searched again.
  size_t from = 0;
  for (size_t i = 0; i < prompt.image_tiles.size(); ++i) {
    int tiles = prompt.image_tiles[i];
    require(tiles > 0, "chat prompt: image {} has {} tiles, must be at least 1", i, tiles);
    size_t at = text.find(kImagePlaceholder, from);
    require(at != std::string::npos, "chat prompt: {} images but only {} '<image>' placeholders", prompt.image_tiles.size(), i);
    std::string block = image_token_block(tokens_per_tile * tiles);
    text.replace(at, kImagePlaceholder.size(), block);
    from = at + block.size();
  }
  return text;
}

}  // namespace sgdrive
