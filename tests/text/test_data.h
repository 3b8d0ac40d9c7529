// The Qwen2.5 vocabulary the tokenizer tests read (docs/reference/internvl3.md §10), fetched by
// scripts/fetch-test-data into $SGDRIVE_TEST_DATA (default ~/.cache/sgdrive).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "text/tokenizer.h"

namespace sgdrive::testing {

inline std::string qwen3_tokenizer_json_path() {
  const char* dir = std::getenv("SGDRIVE_TEST_DATA");
  const char* home = std::getenv("HOME");
  std::string base = dir && *dir ? dir : std::string(home ? home : "") + "/.cache/sgdrive";
  return base + "/qwen3-tokenizer-3.7.2/tokenizer.json";
}

inline const char* kFetchHint = "the Qwen2.5 vocabulary is missing: run scripts/fetch-test-data";

struct QwenFixture {
  std::unique_ptr<Tokenizer> internvl3;  // null when the file is missing
  std::vector<AddedToken> file_added;    // the file's own added tokens (Qwen3's 26)
};

// InternVL3's tokenizer as far as it can be rebuilt (§10, use 1): the Qwen3 copy of the Qwen2.5
// vocabulary with its added tokens (151643-151668) replaced by InternVL3's 31 (151643-151673).
// Loaded once (≈1 s). Tests ASSERT it is there, failing with kFetchHint otherwise.
inline const QwenFixture& qwen_fixture() {
  static const QwenFixture fixture = [] {
    QwenFixture f;
    std::string path = qwen3_tokenizer_json_path();
    if (std::FILE* file = std::fopen(path.c_str(), "rb")) std::fclose(file);
    else return f;
    f.internvl3 = std::make_unique<Tokenizer>(Tokenizer::from_tokenizer_json(path));
    f.file_added = f.internvl3->added_tokens();
    f.internvl3->set_added_tokens(internvl3_added_tokens());
    return f;
  }();
  return fixture;
}

inline const Tokenizer* internvl3_tokenizer() { return qwen_fixture().internvl3.get(); }

}  // namespace sgdrive::testing
