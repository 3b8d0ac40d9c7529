// UTF-8 handling the tokenizer needs (docs/reference/internvl3.md §8.3, §8.6): strict validation of input
// text, Python-style "replace" decoding of token bytes, and NFC normalisation (ICU).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace sgdrive {

// Offset of the first byte that does not start a well-formed UTF-8 sequence (Unicode Table 3-7:
// no overlongs, no surrogates, nothing above U+10FFFF), or npos when `text` is valid.
size_t find_invalid_utf8(std::string_view text);

// Decodes bytes the way Python's bytes.decode("utf-8", "replace") does: each maximal ill-formed
// subpart becomes one U+FFFD, e.g. a truncated 3-byte sequence "\xE4\xBD" gives one U+FFFD.
std::string utf8_replace_invalid(std::string_view bytes);

// NFC of valid UTF-8 text (ASCII and already-normalised text are returned unchanged, fast).
std::string nfc(std::string_view text);

// UTF-8 encoding of one code point (< 0x110000, not a surrogate).
std::string utf8_encode(char32_t code_point);

}  // namespace sgdrive
