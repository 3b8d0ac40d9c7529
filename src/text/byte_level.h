// The byte-level alphabet of GPT-2 / Qwen2 BPE (`bytes_to_unicode`, docs/reference/internvl3.md §8.5): every
// byte is written as one printable code point, and the 256 byte symbols are the first 256 ids.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace sgdrive {

struct ByteLevelAlphabet {
  std::array<char32_t, 256> symbol_of_byte;  // byte -> code point of its symbol
  std::array<int32_t, 256> id_of_byte;       // byte -> token id 0..255 (bytes_to_unicode list order)
  std::array<uint8_t, 256> byte_of_id;       // token id 0..255 -> byte
  std::array<std::string, 256> utf8_of_id;   // token id 0..255 -> UTF-8 of its symbol
};

const ByteLevelAlphabet& byte_level_alphabet();

// The byte-level string of raw bytes, e.g. " hi" -> "Ġhi" (U+0120 'h' 'i').
std::string bytes_to_symbols(const std::string& bytes);

}  // namespace sgdrive
