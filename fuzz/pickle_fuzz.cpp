// libFuzzer target: the restricted unpickler (navsim/pickle.h). Any input must parse or throw
// sgdrive's Error; a crash, a sanitizer report or another exception is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/error.h"
#include "navsim/pickle.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const sgdrive::pickle::Value v = sgdrive::pickle::load(std::string(reinterpret_cast<const char*>(data), size), "fuzz");
    if (v.is(sgdrive::pickle::Value::Kind::array)) (void)sgdrive::pickle::numbers(v, "fuzz");
  } catch (const sgdrive::Error&) {
  }
  return 0;
}
