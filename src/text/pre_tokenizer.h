// The Qwen2 pre-tokenizer (docs/reference/internvl3.md §8.4): the text is cut into pieces by one regex, each
// piece is then BPE-encoded on its own. Compiled once with PCRE2 (UTF | UCP, JIT).
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace sgdrive {

class PreTokenizer {
 public:
  PreTokenizer();

  // The pieces of valid UTF-8 `text`, in order; they tile it (concatenated they give it back).
  // Thread-safe: match data is per call.
  std::vector<std::string_view> split(std::string_view text) const;

  // The pattern as HF's tokenizer.json and tokenization_qwen2.py write it (with \s). split() runs
  // the equivalent form with the Unicode White_Space set spelled out, which matches the Python and
  // Rust references exactly where PCRE2's \s differs (U+180E), §8.4.
  static const std::string& hf_pattern();

 private:
  struct Compiled;
  std::shared_ptr<const Compiled> compiled_;
};

}  // namespace sgdrive
