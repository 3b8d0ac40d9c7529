// UTF-8 validation and replacement decoding, NFC, and the byte-level alphabet (docs/reference/internvl3.md §8.5).
#include <gtest/gtest.h>

#include "text/byte_level.h"
#include "text/unicode.h"

namespace sgdrive {
namespace {

const std::string kFFFD = "\xEF\xBF\xBD";

TEST(Utf8, FindsTheFirstInvalidByte) {
  EXPECT_EQ(find_invalid_utf8("héllo 🦙"), std::string::npos);
  EXPECT_EQ(find_invalid_utf8("ab\xFF"), 2u);
  EXPECT_EQ(find_invalid_utf8("a\xC0\xAF"), 1u);          // overlong '/'
  EXPECT_EQ(find_invalid_utf8("\xED\xA0\x80"), 0u);       // surrogate U+D800
  EXPECT_EQ(find_invalid_utf8("x\xF4\x90\x80\x80"), 1u);  // above U+10FFFF
  EXPECT_EQ(find_invalid_utf8("\xE4\xBD"), 0u);           // truncated
}

TEST(Utf8, ReplacesLikePython) {
  // Expected strings from Python's bytes.decode("utf-8", "replace") rules (maximal subparts).
  EXPECT_EQ(utf8_replace_invalid("\xE4\xBD"), kFFFD);
  EXPECT_EQ(utf8_replace_invalid("\xE4\xBD" "A"), kFFFD + "A");
  EXPECT_EQ(utf8_replace_invalid("\xFF"), kFFFD);
  EXPECT_EQ(utf8_replace_invalid("\xED\xA0\x80"), kFFFD + kFFFD + kFFFD);
  EXPECT_EQ(utf8_replace_invalid("\xF0\x9F\xA6"), kFFFD);
  EXPECT_EQ(utf8_replace_invalid("\x80\x80"), kFFFD + kFFFD);
  EXPECT_EQ(utf8_replace_invalid("ok \xF0\x9F\xA6\x99"), "ok 🦙");
}

TEST(Utf8, EncodesCodePoints) {
  EXPECT_EQ(utf8_encode(U'A'), "A");
  EXPECT_EQ(utf8_encode(0x120), "\xC4\xA0");
  EXPECT_EQ(utf8_encode(0x4F60), "你");
  EXPECT_EQ(utf8_encode(0x1F999), "🦙");
}

TEST(Nfc, ComposesAndKeepsNormalisedText) {
  EXPECT_EQ(nfc("e\xCC\x81"), "\xC3\xA9");  // e + U+0301 -> é
  EXPECT_EQ(nfc("caf\xC3\xA9"), "caf\xC3\xA9");
  EXPECT_EQ(nfc("plain ascii"), "plain ascii");
  EXPECT_EQ(nfc("\xE2\x84\xAB"), "\xC3\x85");  // U+212B ANGSTROM SIGN -> U+00C5
}

TEST(ByteLevel, MatchesTheSpecExamples) {
  const ByteLevelAlphabet& a = byte_level_alphabet();
  // §8.5: space -> Ġ (id 220), LF -> Ċ (198), TAB -> ĉ (197), CR -> č (201), 0x7F -> U+0121, 0xAD -> U+0143.
  EXPECT_EQ(a.symbol_of_byte[0x20], char32_t(0x120));
  EXPECT_EQ(a.id_of_byte[0x20], 220);
  EXPECT_EQ(a.id_of_byte['\n'], 198);
  EXPECT_EQ(a.id_of_byte['\t'], 197);
  EXPECT_EQ(a.id_of_byte['\r'], 201);
  EXPECT_EQ(a.symbol_of_byte[0x7F], char32_t(0x121));
  EXPECT_EQ(a.symbol_of_byte[0xAD], char32_t(0x143));
  EXPECT_EQ(a.symbol_of_byte['A'], char32_t('A'));
  // Id layout: 0-93 = 0x21-0x7E, 94-105 = 0xA1-0xAC, 106-187 = 0xAE-0xFF, 188-220 = 0x00-0x20,
  // 221-254 = 0x7F-0xA0, 255 = 0xAD.
  EXPECT_EQ(a.id_of_byte[0x21], 0);
  EXPECT_EQ(a.id_of_byte[0x7E], 93);
  EXPECT_EQ(a.id_of_byte[0xA1], 94);
  EXPECT_EQ(a.id_of_byte[0xAE], 106);
  EXPECT_EQ(a.id_of_byte[0xFF], 187);
  EXPECT_EQ(a.id_of_byte[0x00], 188);
  EXPECT_EQ(a.id_of_byte[0x7F], 221);
  EXPECT_EQ(a.id_of_byte[0xA0], 254);
  EXPECT_EQ(a.id_of_byte[0xAD], 255);
  for (int b = 0; b < 256; ++b) EXPECT_EQ(a.byte_of_id[a.id_of_byte[b]], b);
  EXPECT_EQ(bytes_to_symbols(" hi\n"), "\xC4\xA0hi\xC4\x8A");
}

}  // namespace
}  // namespace sgdrive
