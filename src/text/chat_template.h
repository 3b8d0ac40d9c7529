// InternVL's `internvl2_5` prompt template (docs/reference/internvl3.md §7): ChatML turns behind a system
// block, and `<image>` placeholders expanded to the image's context tokens.
#pragma once

#include <string>
#include <vector>

namespace sgdrive {

// The default InternVL3 system message (§7), exact bytes.
const std::string& internvl_system_prompt();

struct ChatExchange {
  std::string question, answer;
};

struct ChatPrompt {
  std::string system = internvl_system_prompt();
  std::vector<ChatExchange> history;  // earlier turns, oldest first
  std::string question;
  std::vector<int> image_tiles;   // per image, in placeholder order: its number of tiles N_i
};

// The prompt text, ending with "<|im_start|>assistant\n". As in the reference chat():
// * a first question (no history) with images and no `<image>` gets "<image>\n" prepended;
// * the i-th `<image>` of the whole prompt becomes "<img>" + "<IMG_CONTEXT>" x (tokens_per_tile * N_i)
//   + "</img>" (tokens_per_tile: 256 for InternVL3-2B's 448-px tiles, fewer for the tiny model);
// * placeholders beyond the number of images stay literal text. More images than placeholders is
//   an error (the reference would silently drop those images).
std::string build_chat_prompt(const ChatPrompt& prompt, int tokens_per_tile);

// "<img>" + "<IMG_CONTEXT>" x context_tokens + "</img>".
std::string image_token_block(int context_tokens);

}  // namespace sgdrive
