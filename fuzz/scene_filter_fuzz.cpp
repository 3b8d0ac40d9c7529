// libFuzzer target: NAVSIM scene-filter yamls (navsim/scene_filter.h).
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/error.h"
#include "navsim/scene_filter.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    sgdrive::parse_scene_filter(std::string(reinterpret_cast<const char*>(data), size), "fuzz");
  } catch (const sgdrive::Error&) {
  }
  return 0;
}
