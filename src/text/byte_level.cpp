#include "text/byte_level.h"

#include "text/unicode.h"

namespace sgdrive {
namespace {

bool printable(int b) { return (b >= 0x21 && b <= 0x7E) || (b >= 0xA1 && b <= 0xAC) || (b >= 0xAE && b <= 0xFF); }

ByteLevelAlphabet make_alphabet() {
  ByteLevelAlphabet a{};
  // §8.5: the 188 printable bytes map to themselves and come first, in byte order; the other 68
  // follow in byte order and map to U+0100, U+0101, ...
  int id = 0;
  for (int b = 0; b < 256; ++b)
    if (printable(b)) a.symbol_of_byte[b] = char32_t(b), a.id_of_byte[b] = id++;
  char32_t next = 0x100;
  for (int b = 0; b < 256; ++b)
    if (!printable(b)) a.symbol_of_byte[b] = next++, a.id_of_byte[b] = id++;
  for (int b = 0; b < 256; ++b) {
    a.byte_of_id[a.id_of_byte[b]] = uint8_t(b);
    a.utf8_of_id[a.id_of_byte[b]] = utf8_encode(a.symbol_of_byte[b]);
  }
  return a;
}

}  // namespace

const ByteLevelAlphabet& byte_level_alphabet() {
  static const ByteLevelAlphabet alphabet = make_alphabet();
  return alphabet;
}

std::string bytes_to_symbols(const std::string& bytes) {
  const ByteLevelAlphabet& a = byte_level_alphabet();
  std::string out;
  for (char c : bytes) out += a.utf8_of_id[a.id_of_byte[uint8_t(c)]];
  return out;
}

}  // namespace sgdrive
