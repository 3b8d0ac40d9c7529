// libFuzzer target: binary PCD point clouds (navsim/pcd.h).
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/error.h"
#include "navsim/pcd.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    sgdrive::parse_pcd(std::string(reinterpret_cast<const char*>(data), size), "fuzz");
  } catch (const sgdrive::Error&) {
  }
  return 0;
}
