// Presets shipped in configs/<group>/<name>.json, compiled into the binary (cmake/embed_presets.cmake).
#pragma once

#include <string>
#include <vector>

namespace sgdrive {

struct BuiltinPreset {
  std::string group, name, json;
};

const std::vector<BuiltinPreset>& all_builtin_presets();

// The presets of one group (e.g. "world"), in name order.
std::vector<BuiltinPreset> builtin_presets(const std::string& group);

}  // namespace sgdrive
