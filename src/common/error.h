// One error type for everything a user can get wrong (bad files, bad fields, bad flags).
// The CLI catches it, prints the message once and exits non-zero; it never aborts.
#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace sgdrive {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// fail("{}: field '{}' must be positive", path, key) throws Error with the formatted text.
template <typename... Args>
[[noreturn]] void fail(fmt::format_string<Args...> format, Args&&... args) {
  throw Error(fmt::format(format, std::forward<Args>(args)...));
}

// Precondition on user-controlled input: throws Error rather than asserting.
template <typename... Args>
void require(bool condition, fmt::format_string<Args...> format, Args&&... args) {
  if (!condition) throw Error(fmt::format(format, std::forward<Args>(args)...));
}

}  // namespace sgdrive
