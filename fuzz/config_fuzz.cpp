// libFuzzer target: the strict JSON config reader (common/config.h) — the parser's depth limit
// and repeated-key check, every typed conversion on every key, nested sections, and a whole
// TrainConfig (train/train_config.h) read from the text.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/error.h"
#include "train/train_config.h"

namespace {

template <typename T>
void try_get(sgdrive::ConfigReader& reader, const std::string& key) {
  try {
    T value{};
    reader.get(key, value);
  } catch (const sgdrive::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::json json = sgdrive::parse_json(text, "fuzz");
    sgdrive::ConfigReader reader(json, "fuzz");
    for (const auto& item : json.items()) {
      try_get<int>(reader, item.key());
      try_get<uint32_t>(reader, item.key());
      try_get<int64_t>(reader, item.key());
      try_get<uint64_t>(reader, item.key());
      try_get<float>(reader, item.key());
      try_get<double>(reader, item.key());
      try_get<bool>(reader, item.key());
      try_get<std::string>(reader, item.key());
      try_get<std::vector<int>>(reader, item.key());
      try_get<std::vector<std::string>>(reader, item.key());
      try {
        int ranged = 0;
        reader.get(item.key(), ranged, -5, 5);
      } catch (const sgdrive::Error&) {
      }
    }
    sgdrive::ConfigReader train(json, "fuzz");
    sgdrive::TrainConfig config;
    read_config(train, config);
    sgdrive::json_differences(json, sgdrive::parse_json_or_null(text.substr(0, text.size() / 2)));
  } catch (const sgdrive::Error&) {
  }
  return 0;
}
