#include "common/rank_environment.h"

#include <cstdlib>

#include "common/error.h"

namespace sgdrive {
namespace {

// The variable `name`, parsed whole by `parse` (std::stoi, std::stod) and in [low, high].
template <typename T, typename Parse>
T number(const EnvLookup& lookup, const std::string& name, T low, T high, const char* kind, Parse parse) {
  const std::optional<std::string> text = lookup(name);
  require(text.has_value(), "{} is not set: a distributed job (WORLD_SIZE set) needs it", name);
  size_t used = 0;
  T value{};
  try {
    value = parse(*text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  require(used == text->size() && !text->empty() && value >= low && value <= high,
          "{}='{}': expected {} in [{}, {}]", name, *text, kind, low, high);
  return value;
}

int integer(const EnvLookup& lookup, const std::string& name, int low, int high) {
  return number(lookup, name, low, high, "an integer",
                [](const std::string& s, size_t* used) { return std::stoi(s, used); });
}

}  // namespace

std::optional<std::string> process_env(const std::string& name) {
  const char* value = std::getenv(name.c_str());
  return value ? std::optional<std::string>(value) : std::nullopt;
}

RankEnvironment rank_environment(const EnvLookup& lookup) {
  RankEnvironment env;
  if (!lookup("WORLD_SIZE")) return env;
  env.world_size = integer(lookup, "WORLD_SIZE", 1, 1 << 20);
  env.rank = integer(lookup, "RANK", 0, env.world_size - 1);
  env.local_world_size =
      lookup("LOCAL_WORLD_SIZE") ? integer(lookup, "LOCAL_WORLD_SIZE", 1, env.world_size) : env.world_size;
  env.local_rank = lookup("LOCAL_RANK") ? integer(lookup, "LOCAL_RANK", 0, env.local_world_size - 1) : env.rank;
  const std::optional<std::string> addr = lookup("MASTER_ADDR");
  require(addr.has_value() && !addr->empty(), "MASTER_ADDR is not set: a distributed job (WORLD_SIZE set) needs it");
  env.master_addr = *addr;
  env.master_port = integer(lookup, "MASTER_PORT", 1, 65535);
  if (lookup("SGDRIVE_DIST_TIMEOUT"))
    env.timeout_s = number(lookup, "SGDRIVE_DIST_TIMEOUT", 1e-3, 1e7, "seconds",
                           [](const std::string& s, size_t* used) { return std::stod(s, used); });
  return env;
}

}  // namespace sgdrive
