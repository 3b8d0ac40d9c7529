// libFuzzer target: GeoPackage geometry blobs (navsim/geopackage_geometry.h).
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/error.h"
#include "navsim/geopackage_geometry.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    sgdrive::parse_gpkg_geometry(std::string(reinterpret_cast<const char*>(data), size), "fuzz");
  } catch (const sgdrive::Error&) {
  }
  return 0;
}
