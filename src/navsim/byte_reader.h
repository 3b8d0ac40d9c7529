// Bounds-checked reading of a binary format held in memory, shared by the format parsers: each read
// checks the bytes that remain first (a length prefix longer than the rest is an error, never an
// allocation), and errors name the file and the byte offset.
#pragma once

#include <cstdint>
#include <string>
#include <utility>

#include "common/error.h"

namespace sgdrive {

class ByteReader {
 public:
  // `where` names the source in errors; `what` the format, in "truncated <what>".
  ByteReader(const std::string& bytes, const std::string& where, const char* what)
      : in_(bytes), where_(where), what_(what) {}

  template <typename... Args>
  [[noreturn]] void error_at(size_t at, fmt::format_string<Args...> format, Args&&... args) const {
    fail("{}: byte {}: {}", where_, at, fmt::format(format, std::forward<Args>(args)...));
  }
  template <typename... Args>
  [[noreturn]] void error(fmt::format_string<Args...> format, Args&&... args) const {
    error_at(pos_, format, std::forward<Args>(args)...);
  }

  size_t position() const { return pos_; }
  size_t left() const { return in_.size() - pos_; }
  void need(uint64_t n) const {
    if (n > left()) error("truncated {}: {} more bytes needed, {} left", what_, n, left());
  }
  void skip(size_t n) {
    need(n);
    pos_ += n;
  }
  uint8_t byte() {
    need(1);
    return uint8_t(in_[pos_++]);
  }
  uint64_t unsigned_bytes(size_t n, bool little = true) {  // n ≤ 8 bytes in either byte order
    need(n);
    uint64_t v = 0;
    for (size_t i = 0; i < n; ++i) v |= uint64_t(uint8_t(in_[pos_ + (little ? i : n - 1 - i)])) << (8 * i);
    pos_ += n;
    return v;
  }
  std::string take(uint64_t n) {
    need(n);
    std::string s = in_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  std::string line() {  // up to the next newline, which is consumed
    const size_t end = in_.find('\n', pos_);
    if (end == std::string::npos) error("truncated {}: a line without its newline", what_);
    std::string s = in_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return s;
  }

 private:
  const std::string& in_;
  const std::string& where_;
  const char* what_;
  size_t pos_ = 0;
};

}  // namespace sgdrive
