#include "common/presets.h"

namespace sgdrive {

std::vector<BuiltinPreset> builtin_presets(const std::string& group) {
  std::vector<BuiltinPreset> out;
  for (const auto& p : all_builtin_presets())
    if (p.group == group) out.push_back(p);
  return out;
}

}  // namespace sgdrive
