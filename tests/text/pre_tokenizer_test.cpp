// The Qwen2 split regex on the tricky cases of docs/reference/internvl3.md §8.4 (expected pieces worked out from
// the alternatives' definitions).
#include <gtest/gtest.h>

#include "text/pre_tokenizer.h"

namespace sgdrive {
namespace {

std::vector<std::string> pieces(const std::string& text) {
  static const PreTokenizer pre;
  std::vector<std::string> out;
  for (std::string_view p : pre.split(text)) out.emplace_back(p);
  return out;
}

using V = std::vector<std::string>;

TEST(PreTokenizer, WordsNumbersAndPunctuation) {
  EXPECT_EQ(pieces("Hello, world!"), (V{"Hello", ",", " world", "!"}));
  EXPECT_EQ(pieces("12345"), (V{"1", "2", "3", "4", "5"}));
  EXPECT_EQ(pieces("ied 4 ½ months"), (V{"ied", " ", "4", " ", "½", " months"}));
  EXPECT_EQ(pieces(" this is 🦙.cpp"), (V{" this", " is", " 🦙.", "cpp"}));
  EXPECT_EQ(pieces("x):\n"), (V{"x", "):\n"}));
}

TEST(PreTokenizer, Contractions) {
  EXPECT_EQ(pieces("don't"), (V{"don", "'t"}));
  EXPECT_EQ(pieces("they'LL it'S"), (V{"they", "'LL", " it", "'S"}));
  EXPECT_EQ(pieces("it’s"), (V{"it", "’s"}));   // U+2019 is not an apostrophe here
  EXPECT_EQ(pieces("it'ſ"), (V{"it", "'ſ"}));   // (?i) with UCP: ſ folds to s, as in the references
  EXPECT_EQ(pieces("' era"), (V{"'", " era"}));
}

TEST(PreTokenizer, WhitespaceRuns) {
  EXPECT_EQ(pieces("   Hello"), (V{"  ", " Hello"}));     // the last space prefixes the word
  EXPECT_EQ(pieces("Hello   "), (V{"Hello", "   "}));     // at the end the run is whole
  EXPECT_EQ(pieces("a  b"), (V{"a", " ", " b"}));
  EXPECT_EQ(pieces("1 2"), (V{"1", " ", "2"}));           // alternative 7: a space before a digit
  EXPECT_EQ(pieces("\n\n\n"), (V{"\n\n\n"}));
  EXPECT_EQ(pieces("\t\n"), (V{"\t\n"}));
  EXPECT_EQ(pieces("\n ="), (V{"\n", " ="}));
  EXPECT_EQ(pieces("x \t\ny"), (V{"x", " \t\n", "y"}));
  EXPECT_EQ(pieces("a \n b"), (V{"a", " \n", " b"}));
  EXPECT_EQ(pieces("x  \r\n  y"), (V{"x", "  \r\n", " ", " y"}));  // alternative 5 backtracks to the last LF
  EXPECT_EQ(pieces("line1\r\nline2\rline3\n"), (V{"line", "1", "\r\n", "line", "2", "\r", "line", "3", "\n"}));
}

TEST(PreTokenizer, UnicodeWhitespaceAndMarks) {
  EXPECT_EQ(pieces("\u00A0Hello"), (V{"\u00A0Hello"}));  // NBSP: whitespace, one-char word prefix
  EXPECT_EQ(pieces("Hello\u3000\u3000world"), (V{"Hello", "\u3000", "\u3000world"}));
  EXPECT_EQ(pieces("a\u2028\u2028"), (V{"a", "\u2028\u2028"}));
  // U+180E is not White_Space (Unicode >= 6.3): a symbol run, not a space run (§8.4 variant).
  EXPECT_EQ(pieces("x\u180E\u180Ey"), (V{"x", "\u180E\u180E", "y"}));
  EXPECT_EQ(pieces("e\u0301x"), (V{"e", "\u0301x"}));  // a combining mark breaks the letter run
}

TEST(PreTokenizer, PiecesTileLongRuns) {
  std::string spaces(200000, ' ');
  EXPECT_EQ(pieces(spaces), (V{spaces}));
  std::string text = spaces + "x" + std::string(100000, '!');
  EXPECT_EQ(pieces(text), (V{spaces.substr(1), " x", std::string(100000, '!')}));
}

}  // namespace
}  // namespace sgdrive
