#include "train/hub_export.h"

#include <nlohmann/json.hpp>

#include <filesystem>

#include "common/atomic_file.h"
#include "common/error.h"
#include "model/vlm/safetensors.h"
#include "model/vlm/vlm_config.h"
#include "model/vlm/weights.h"
#include "text/hf_tokenizer_files.h"
#include "train/stage1_run.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

void write_json(const fs::path& path, const json& value) { write_file_atomic(path.string(), value.dump(2) + "\n"); }

}  // namespace

void export_world_run(const std::string& run_dir, const std::string& out, const std::string& dtype) {
  const torch::ScalarType type = vlm::parse_dtype(dtype);
  require(!fs::exists(out), "{}: already exists; choose another folder", out);
  const WorldRun run = load_world_run(run_dir);
  const fs::path partial = out + ".partial";
  fs::remove_all(partial);
  fs::create_directories(partial);

  vlm::save_weights(*run.model->vlm, partial.string(), type);
  vlm::TensorMap world;
  for (const auto& item : run.model->named_parameters())
    if (item.key().rfind("vlm.", 0) != 0) world[item.key()] = item.value().detach().to(torch::kCPU, type);
  vlm::write_safetensors((partial / "sgdrive_simworld.safetensors").string(), world, {{"format", "pt"}});

  json config = vlm::hf_vlm_config_json(run.config.vlm_config);
  config["sgdrive_run_config"] = read_json_file((fs::path(run_dir) / "config.json").string());
  write_json(partial / "config.json", config);
  write_model_tokenizer(partial.string(), run.tokenizer, run.config.vlm_config.llm.max_positions);
  const fs::path thresholds = fs::path(run_dir) / "detection_thresholds.json";
  if (fs::exists(thresholds)) fs::copy_file(thresholds, partial / "detection_thresholds.json");
  fs::rename(partial, out);
}

}  // namespace sgdrive
