#include "train/checkpoint.h"

#include <ATen/CPUGeneratorImpl.h>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/error.h"
#include "model/vlm/safetensors.h"
#include "train/train_config.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
using vlm::Metadata;
using vlm::TensorMap;

constexpr const char* kStateFormat = "sgdrive-train-state";
constexpr int kStateVersion = 1;

std::string hex(const torch::Tensor& bytes) {
  const torch::Tensor b = bytes.contiguous();
  const uint8_t* data = b.data_ptr<uint8_t>();
  std::string out;
  out.reserve(2 * b.numel());
  for (int64_t i = 0; i < b.numel(); ++i) out += fmt::format("{:02x}", data[i]);
  return out;
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

torch::Tensor unhex(const std::string& text, const std::string& where) {
  require(text.size() % 2 == 0, "{}: 'torch_generator_state' is not a hex string", where);
  torch::Tensor out = torch::empty({int64_t(text.size() / 2)}, torch::kUInt8);
  uint8_t* data = out.data_ptr<uint8_t>();
  for (size_t i = 0; i < text.size(); i += 2) {
    const int hi = hex_digit(text[i]), lo = hex_digit(text[i + 1]);
    require(hi >= 0 && lo >= 0, "{}: 'torch_generator_state' is not a hex string", where);
    data[i / 2] = uint8_t(hi * 16 + lo);
  }
  return out;
}

at::Generator cpu_generator() { return at::detail::getDefaultCPUGenerator(); }

std::string required_file(const std::string& dir, const std::string& name) {
  const std::string path = (fs::path(dir) / name).string();
  require(fs::is_regular_file(path), "checkpoint {}: missing {}", dir, name);
  return path;
}

TrainState read_state(const std::string& path) {
  ConfigReader reader = ConfigReader::from_file(path);
  std::string format;
  int version = 0;
  std::string generator;
  TrainState state;
  reader.require("format", format);
  require(format == kStateFormat, "{}: field 'format' = '{}': expected '{}'", path, format, kStateFormat);
  reader.require("version", version);
  require(version == kStateVersion, "{}: field 'version' = {}: expected {}", path, version, kStateVersion);
  reader.require("step", state.step);
  reader.require("samples_seen", state.samples_seen);
  require(state.step >= 0 && state.samples_seen >= 0, "{}: 'step' and 'samples_seen' must be non-negative", path);
  reader.require("torch_generator_state", generator);
  reader.finish();
  at::Generator gen = cpu_generator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  try {
    gen.set_state(unhex(generator, path));
  } catch (const c10::Error&) {
    fail("{}: 'torch_generator_state' is not a CPU generator state", path);
  }
  return state;
}

std::string state_json(const TrainState& state) {
  at::Generator gen = cpu_generator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  const nlohmann::json j = {{"format", kStateFormat},           {"version", kStateVersion},
                            {"step", state.step},               {"samples_seen", state.samples_seen},
                            {"torch_generator_state", hex(gen.get_state())}};
  return j.dump(1) + "\n";
}

std::string step_folder(int64_t step) { return fmt::format("step-{:08d}", step); }

}  // namespace

std::map<std::string, torch::Tensor> named_tensors(const torch::nn::Module& model) {
  std::map<std::string, torch::Tensor> out;
  for (const auto& p : model.named_parameters()) out[p.key()] = p.value();
  for (const auto& b : model.named_buffers()) out[b.key()] = b.value();
  return out;
}

void read_tensors_into(const std::string& path, const std::map<std::string, torch::Tensor>& targets) {
  const vlm::SafetensorsFile file(path);
  for (const auto& [name, entry] : file.entries())
    require(targets.count(name), "{}: tensor '{}' is not in the model", path, name);
  torch::NoGradGuard no_grad;
  for (const auto& [name, t] : targets) {
    require(file.entries().count(name), "{}: missing tensor '{}'", path, name);
    const torch::Tensor value = file.read(name, t.scalar_type());
    require(value.sizes() == t.sizes(), "{}: tensor '{}' has the wrong shape", path, name);
    t.copy_(value);
  }
}

std::string save_checkpoint(const std::string& run_dir, const torch::nn::Module& model,
                            const OptimizerState& optimizer, const TrainState& state,
                            const std::string& config_json, const std::map<std::string, torch::Tensor>* average) {
  const fs::path run(run_dir);
  const fs::path final_dir = run / step_folder(state.step);
  const fs::path temp_dir = run / fmt::format(".{}.tmp-{}", step_folder(state.step), ::getpid());
  fs::remove_all(temp_dir);
  fs::create_directories(temp_dir);
  TensorMap weights;
  for (const auto& [name, t] : named_tensors(model)) weights[name] = t.detach();
  vlm::write_safetensors((temp_dir / "model.safetensors").string(), weights, {{"format", "pt"}});
  if (average) vlm::write_safetensors((temp_dir / kAverageFile).string(), *average, {{"format", "pt"}});
  Metadata metadata = optimizer.metadata;
  metadata["format"] = "pt";
  vlm::write_safetensors((temp_dir / "optimizer.safetensors").string(), optimizer.tensors, metadata);
  write_file_atomic((temp_dir / "state.json").string(), state_json(state));
  write_file_atomic((temp_dir / "config.json").string(), config_json);
  fs::remove_all(final_dir);
  fs::rename(temp_dir, final_dir);
  write_file_atomic((run / "latest").string(), step_folder(state.step) + "\n");
  // The older checkpoints, and what saves killed before they finished left (.step-N.tmp-PID).
  for (const auto& entry : fs::directory_iterator(run)) {
    const std::string name = entry.path().filename().string();
    const bool older = name.rfind("step-", 0) == 0 && entry.path() != final_dir;
    const bool unfinished = name.rfind(".step-", 0) == 0 && name.find(".tmp-") != std::string::npos;
    if (entry.is_directory() && (older || unfinished)) fs::remove_all(entry.path());
  }
  return final_dir.string();
}

RunLock::RunLock(const std::string& run_dir) {
  const std::string path = (fs::path(run_dir) / ".lock").string();
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  require(fd_ >= 0, "{}: cannot open ({})", path, std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    fail("{}: another process is training this run; wait for it, or stop it, before resuming", run_dir);
  }
}

RunLock::~RunLock() { ::close(fd_); }

bool has_checkpoint(const std::string& run_dir) { return fs::exists(fs::path(run_dir) / "latest"); }

std::string latest_checkpoint(const std::string& run_dir) {
  const fs::path latest = fs::path(run_dir) / "latest";
  require(fs::is_regular_file(latest), "{}: not a training run (no 'latest' checkpoint file)", run_dir);
  std::string name = read_file(latest.string());
  while (!name.empty() && std::isspace(uint8_t(name.back()))) name.pop_back();
  require(name.rfind("step-", 0) == 0 && name.find('/') == std::string::npos, "{}: garbled (names '{}')",
          latest.string(), name);
  const fs::path dir = fs::path(run_dir) / name;
  require(fs::is_directory(dir), "{}: names checkpoint '{}', which is missing", latest.string(), dir.string());
  return dir.string();
}

void load_model_weights(const std::string& checkpoint_dir, torch::nn::Module& model) {
  const bool averaged = fs::is_regular_file(fs::path(checkpoint_dir) / kAverageFile);
  read_tensors_into(required_file(checkpoint_dir, averaged ? kAverageFile : "model.safetensors"), named_tensors(model));
}

std::string checkpoint_config(const std::string& checkpoint_dir) {
  return read_file(required_file(checkpoint_dir, "config.json"));
}

RunConfigText run_config_text(const std::string& config_path, bool resume, const std::string& run_dir,
                              const std::string& defaults) {
  if (!config_path.empty()) return {read_file(config_path), config_path};
  if (!resume) return {"{}\n", defaults};
  const std::string started = (fs::path(run_dir) / "config.json").string();  // written as the run starts
  if (!has_checkpoint(run_dir) && fs::is_regular_file(started)) return {read_file(started), started};
  const std::string checkpoint = latest_checkpoint(run_dir);
  return {checkpoint_config(checkpoint), checkpoint + "/config.json"};
}

void require_resumable_config(const std::string& stored, const std::string& given, const std::string& where) {
  std::vector<std::string> fixed;
  for (const std::string& field : json_differences(parse_json(stored, where), parse_json(given, where))) {
    const std::string last = field.substr(field.rfind('.') + 1);
    if (std::none_of(std::begin(kResumableTrainFields), std::end(kResumableTrainFields),
                     [&](const char* f) { return last == f; }))
      fixed.push_back(field.empty() ? "(the whole config)" : field);
  }
  require(fixed.empty(), "{}: the configuration differs from the run's in {}; resume with the run's own (only {} may change)",
          where, fmt::join(fixed, ", "), fmt::join(kResumableTrainFields, ", "));
}

TrainState load_checkpoint(const std::string& run_dir, torch::nn::Module& model, ShardedAdamW& optimizer) {
  const std::string dir = latest_checkpoint(run_dir);
  const std::string state_path = required_file(dir, "state.json");
  const std::string optimizer_path = required_file(dir, "optimizer.safetensors");
  read_tensors_into(required_file(dir, "model.safetensors"), named_tensors(model));
  optimizer.load_state(vlm::SafetensorsFile(optimizer_path));
  return read_state(state_path);
}

}  // namespace sgdrive
