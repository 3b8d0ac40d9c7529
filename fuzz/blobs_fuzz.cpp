// libFuzzer target: the data set's blob decoders (scene/serialize.h) — frames, maps, camera and
// LiDAR calibrations, LiDAR points. The first byte picks the decoder; the rest is the blob, whose
// trailing CRC-32 is recomputed first, so mutations reach the payload parsers instead of stopping
// at the checksum (which the dataset tests cover).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "common/error.h"
#include "scene/serialize.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  std::string blob(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (blob.size() >= 4) {
    const uint32_t crc = sgdrive::crc32(std::string_view(blob).substr(0, blob.size() - 4));
    std::memcpy(blob.data() + blob.size() - 4, &crc, 4);
  }
  try {
    switch (data[0] % 5) {
      case 0: sgdrive::decode_frame(blob, "fuzz"); break;
      case 1: {
        sgdrive::Map map;
        sgdrive::decode_map(blob, "fuzz", map);
        break;
      }
      case 2: sgdrive::decode_calibration(blob, "", "fuzz"); break;
      case 3: {
        sgdrive::LidarPointCloud lidar;
        sgdrive::decode_lidar_calibration(blob, "fuzz", lidar);
        break;
      }
      default: {
        sgdrive::LidarPointCloud lidar;
        sgdrive::decode_lidar_points(blob, "fuzz", lidar);
      }
    }
  } catch (const sgdrive::Error&) {
  }
  return 0;
}
