#define PCRE2_CODE_UNIT_WIDTH 8
#include "text/pre_tokenizer.h"

#include <pcre2.h>

#include "common/error.h"

namespace sgdrive {
namespace {

// Unicode White_Space, the set Python's `regex` and Oniguruma use for \s (§8.4).
const std::string kWhiteSpace =
    R"(\t\n\x{0B}\f\r\x{20}\x{85}\x{A0}\x{1680}\x{2000}-\x{200A}\x{2028}\x{2029}\x{202F}\x{205F}\x{3000})";

std::string pcre2_pattern() {
  const std::string& ws = kWhiteSpace;
  return R"((?i:'s|'t|'re|'ve|'m|'ll|'d)|[^\r\n\p{L}\p{N}]?\p{L}+|\p{N}| ?[^)" + ws + R"(\p{L}\p{N}]+[\r\n]*|[)" + ws +
         R"(]*[\r\n]+|[)" + ws + "]+(?![^" + ws + "])|[" + ws + "]+";
}

std::string pcre2_message(int code) {
  PCRE2_UCHAR buffer[256];
  pcre2_get_error_message(code, buffer, sizeof buffer);
  return reinterpret_cast<const char*>(buffer);
}

}  // namespace

struct PreTokenizer::Compiled {
  pcre2_code* code = nullptr;
  ~Compiled() { pcre2_code_free(code); }
};

PreTokenizer::PreTokenizer() {
  auto compiled = std::make_shared<Compiled>();
  std::string pattern = pcre2_pattern();
  int error = 0;
  PCRE2_SIZE error_offset = 0;
  // ANCHORED: each match must start where the previous one ended; the alternatives cover every
  // character, so a failure to match there is a bug, not a skipped gap.
  compiled->code = pcre2_compile(reinterpret_cast<PCRE2_SPTR>(pattern.data()), pattern.size(),
                                 PCRE2_UTF | PCRE2_UCP | PCRE2_ANCHORED, &error, &error_offset, nullptr);
  if (!compiled->code) fail("pre-tokenizer regex: {} at offset {}", pcre2_message(error), error_offset);
  pcre2_jit_compile(compiled->code, PCRE2_JIT_COMPLETE);  // without JIT (unsupported CPU) it still works, slower
  compiled_ = std::move(compiled);
}

std::vector<std::string_view> PreTokenizer::split(std::string_view text) const {
  std::vector<std::string_view> pieces;
  std::unique_ptr<pcre2_match_data, decltype(&pcre2_match_data_free)> match(
      pcre2_match_data_create_from_pattern(compiled_->code, nullptr), &pcre2_match_data_free);
  auto subject = reinterpret_cast<PCRE2_SPTR>(text.data());
  // The caller validated the UTF-8 once; PCRE2 would otherwise re-check the whole text per match.
  uint32_t options = PCRE2_NO_UTF_CHECK;
  for (size_t start = 0; start < text.size();) {
    int rc = pcre2_match(compiled_->code, subject, text.size(), start, options, match.get(), nullptr);
    if (rc == PCRE2_ERROR_JIT_STACKLIMIT)  // a huge run of one class: the interpreter uses the heap
      rc = pcre2_match(compiled_->code, subject, text.size(), start, options | PCRE2_NO_JIT, match.get(), nullptr);
    if (rc < 0) fail("pre-tokenizer: no match at byte {} ({})", start, pcre2_message(rc));
    PCRE2_SIZE end = pcre2_get_ovector_pointer(match.get())[1];
    if (end <= start) fail("pre-tokenizer: empty match at byte {}", start);
    pieces.push_back(text.substr(start, end - start));
    start = end;
  }
  return pieces;
}

const std::string& PreTokenizer::hf_pattern() {
  static const std::string pattern =
      R"((?i:'s|'t|'re|'ve|'m|'ll|'d)|[^\r\n\p{L}\p{N}]?\p{L}+|\p{N}| ?[^\s\p{L}\p{N}]+[\r\n]*|\s*[\r\n]+|\s+(?!\S)|\s+)";
  return pattern;
}

}  // namespace sgdrive
