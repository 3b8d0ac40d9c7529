#include "train/query_cache.h"

#include <numeric>

#include <filesystem>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/error.h"

namespace sgdrive {

namespace {

namespace fs = std::filesystem;
using world_model::kQueryGroups;

constexpr const char* kFormat = "sgdrive-query-cache";
constexpr int kVersion = 1;
// Fields of a scene: the 5 query groups (0 … 4), then status, history, future.
constexpr int kStatus = kQueryGroups, kHistory = kQueryGroups + 1, kFuture = kQueryGroups + 2, kFields = kFuture + 1;

std::string field_name(int field) {
  if (field < kQueryGroups) return world_model::query_group_name(world_model::kAllQueryGroups[field]);
  return field == kStatus ? "status" : field == kHistory ? "history" : "future";
}

bool stored(const QueryCacheLayout& l, int field) { return field >= kQueryGroups || l.tokens[field] > 0; }

// The shape of one scene's field (no batch dimension).
std::vector<int64_t> scene_shape(const QueryCacheLayout& l, int field) {
  if (field < kQueryGroups) return {l.tokens[field], l.width};
  if (field == kStatus) return {l.status_dim};
  if (field == kHistory) return {l.history_dim};
  return {l.poses, 3};
}

std::vector<int64_t> with_rows(std::vector<int64_t> shape, int64_t rows) {
  shape.insert(shape.begin(), rows);
  return shape;
}

torch::ScalarType disk_dtype(const QueryCacheLayout& l, int field) {
  return field < kQueryGroups && l.fp16 ? torch::kHalf : torch::kFloat;
}

std::string shape_text(const std::vector<int64_t>& shape) { return fmt::format("[{}]", fmt::join(shape, ", ")); }

std::string index_path(const std::string& dir) { return (fs::path(dir) / "index.json").string(); }
std::string shard_file(size_t shard) { return fmt::format("shard-{:05d}.safetensors", shard); }

struct Index {
  QueryCacheLayout layout;
  std::vector<std::vector<std::string>> shards;  // scene tokens per shard
};

void write_index(const std::string& dir, const Index& index) {
  nlohmann::json tokens = nlohmann::json::object(), shards = nlohmann::json::array();
  for (int g = 0; g < kQueryGroups; ++g) tokens[field_name(g)] = index.layout.tokens[g];
  for (size_t s = 0; s < index.shards.size(); ++s) shards.push_back({{"file", shard_file(s)}, {"scenes", index.shards[s]}});
  const QueryCacheLayout& l = index.layout;
  const nlohmann::json json = {{"format", kFormat},         {"version", kVersion},          {"dtype", l.fp16 ? "f16" : "f32"},
                               {"width", l.width},          {"tokens", tokens},             {"status_dim", l.status_dim},
                               {"history_dim", l.history_dim}, {"poses", l.poses},          {"shards", shards}};
  write_file_atomic(index_path(dir), json.dump(1) + "\n");
}

Index read_index(const std::string& dir) {
  const std::string path = index_path(dir);
  require(fs::exists(path), "{}: not a query cache (no index.json)", dir);
  ConfigReader r(read_json_file(path), path);
  std::string format, dtype;
  int version = 0;
  r.require("format", format);
  require(format == kFormat, "{}: field 'format' = '{}', expected '{}'", path, format, kFormat);
  r.require("version", version);
  require(version == kVersion, "{}: field 'version' = {}, this build reads version {}", path, version, kVersion);
  Index index;
  QueryCacheLayout& l = index.layout;
  r.require("dtype", dtype);
  require(dtype == "f16" || dtype == "f32", "{}: field 'dtype' = '{}' must be 'f16' or 'f32'", path, dtype);
  l.fp16 = dtype == "f16";
  r.require("width", l.width);
  require(l.width >= 1, "{}: field 'width' must be positive", path);
  ConfigReader tokens = r.child("tokens");
  for (int g = 0; g < kQueryGroups; ++g) tokens.require(field_name(g), l.tokens[g]);
  tokens.finish();
  r.require("status_dim", l.status_dim);
  r.require("history_dim", l.history_dim);
  r.require("poses", l.poses);
  nlohmann::json shards;
  r.require("shards", shards);
  r.finish();
  require(shards.is_array(), "{}: field 'shards' must be an array", path);
  for (size_t s = 0; s < shards.size(); ++s) {
    const nlohmann::json& shard = shards[s];
    require(shard.is_object() && shard.value("file", "") == shard_file(s) && shard.contains("scenes") &&
                shard["scenes"].is_array(),
            "{}: field 'shards[{}]' must be {{\"file\": \"{}\", \"scenes\": [...]}}", path, s, shard_file(s));
    try {
      index.shards.push_back(shard["scenes"].get<std::vector<std::string>>());
    } catch (const nlohmann::json::exception&) {
      fail("{}: field 'shards[{}].scenes' must list scene tokens", path, s);
    }
  }
  return index;
}

// One scene's tensor without its optional leading batch dimension of 1, as float32 on the CPU.
torch::Tensor scene_tensor(const torch::Tensor& t, int64_t dims, const std::string& what) {
  require(t.defined(), "query cache: {} is missing", what);
  require(t.dim() == dims || (t.dim() == dims + 1 && t.size(0) == 1), "query cache: {} must have {} dimensions (or a "
          "leading batch of 1), got {}", what, dims, t.dim());
  torch::Tensor out = (t.dim() == dims ? t : t[0]).detach().to(torch::kCPU, torch::kFloat).contiguous();
  require(torch::isfinite(out).all().item<bool>(), "query cache: {} is not finite", what);
  return out;
}

}  // namespace

bool QueryCacheLayout::operator==(const QueryCacheLayout& o) const {
  return fp16 == o.fp16 && width == o.width && tokens == o.tokens && status_dim == o.status_dim &&
         history_dim == o.history_dim && poses == o.poses;
}

QueryCacheWriter::QueryCacheWriter(std::string dir, QueryCacheOptions options)
    : dir_(std::move(dir)), options_(options), pending_(kFields) {
  require(options.shard_size >= 1, "query cache: shard_size must be positive");
  if (fs::exists(index_path(dir_))) {
    Index index = read_index(dir_);
    require(index.layout.fp16 == options.fp16, "{}: the cache stores {}, the writer was asked for {}", dir_,
            index.layout.fp16 ? "f16" : "f32", options.fp16 ? "f16" : "f32");
    layout_ = index.layout;
    has_layout_ = true;
    shard_tokens_ = std::move(index.shards);
    for (const auto& shard : shard_tokens_) cached_.insert(shard.begin(), shard.end());
  } else {
    fs::create_directories(dir_);
  }
}

void QueryCacheWriter::add(const std::string& token, const world_model::QueryStates& states,
                           const torch::Tensor& status, const torch::Tensor& history,
                           const torch::Tensor& future_normalized) {
  require(!token.empty(), "query cache: empty scene token");
  require(!contains(token), "query cache {}: scene {} is already cached", dir_, token);
  std::vector<torch::Tensor> fields(kFields);
  for (int g = 0; g < kQueryGroups; ++g)
    if (states.groups[g].defined()) fields[g] = scene_tensor(states.groups[g], 2, "query group " + field_name(g));
  fields[kStatus] = scene_tensor(status, 1, "status");
  fields[kHistory] = scene_tensor(history, 1, "history");
  fields[kFuture] = scene_tensor(future_normalized, 2, "future");

  QueryCacheLayout layout;
  layout.fp16 = options_.fp16;
  for (int g = 0; g < kQueryGroups; ++g)
    if (fields[g].defined()) {
      layout.tokens[g] = fields[g].size(0);
      layout.width = fields[g].size(1);
    }
  require(layout.width > 0, "query cache: scene {} has no query states", token);
  layout.status_dim = fields[kStatus].size(0);
  layout.history_dim = fields[kHistory].size(0);
  layout.poses = fields[kFuture].size(0);
  if (!has_layout_) {
    layout_ = layout;
    has_layout_ = true;
  }
  for (int f = 0; f < kFields; ++f) {
    if (!stored(layout_, f)) {
      require(!fields[f].defined(), "query cache {}: scene {} has query group {}, which the cache does not hold",
              dir_, token, field_name(f));
      continue;
    }
    require(fields[f].defined() && fields[f].sizes() == scene_shape(layout_, f),
            "query cache {}: scene {}: {} has shape {}, the cache holds {}", dir_, token, field_name(f),
            fields[f].defined() ? shape_text(fields[f].sizes().vec()) : "none", shape_text(scene_shape(layout_, f)));
  }
  for (int f = 0; f < kFields; ++f)
    if (stored(layout_, f)) pending_[f].push_back(fields[f]);
  pending_tokens_.push_back(token);
  cached_.insert(token);
  if (int(pending_tokens_.size()) >= options_.shard_size) write_shard();
}

void QueryCacheWriter::finish() {
  if (!pending_tokens_.empty()) write_shard();
}

void QueryCacheWriter::write_shard() {
  vlm::TensorMap tensors;
  for (int f = 0; f < kFields; ++f)
    if (stored(layout_, f)) tensors[field_name(f)] = torch::stack(pending_[f]).to(disk_dtype(layout_, f));
  vlm::write_safetensors((fs::path(dir_) / shard_file(shard_tokens_.size())).string(), tensors, {{"format", kFormat}});
  shard_tokens_.push_back(pending_tokens_);
  write_index(dir_, {layout_, shard_tokens_});  // after the shard: the index names complete shards only
  pending_tokens_.clear();
  for (auto& field : pending_) field.clear();
}

QueryCache::QueryCache(const std::string& dir) : dir_(dir) {
  const Index index = read_index(dir);
  layout_ = index.layout;
  std::set<std::string> seen;
  for (size_t s = 0; s < index.shards.size(); ++s) {
    const std::string path = (fs::path(dir) / shard_file(s)).string();
    require(fs::exists(path), "{}: shard {} named by index.json is missing", dir, path);
    auto shard = std::make_unique<vlm::SafetensorsFile>(path);
    const int64_t rows = int64_t(index.shards[s].size());
    int expected_entries = 0;
    for (int f = 0; f < kFields; ++f) {
      if (!stored(layout_, f)) continue;
      ++expected_entries;
      const vlm::TensorEntry& e = shard->entry(field_name(f));
      const std::vector<int64_t> shape = with_rows(scene_shape(layout_, f), rows);
      require(e.shape == shape, "{}: tensor '{}' has shape {}, index.json gives {}", path, e.name, shape_text(e.shape),
              shape_text(shape));
      require(vlm::to_scalar_type(e.dtype) == disk_dtype(layout_, f), "{}: tensor '{}' is {}, index.json gives {}",
              path, e.name, vlm::dtype_name(e.dtype), disk_dtype(layout_, f) == torch::kHalf ? "F16" : "F32");
    }
    require(int(shard->entries().size()) == expected_entries, "{}: holds {} tensors, index.json gives {}", path,
            shard->entries().size(), expected_entries);
    for (int64_t row = 0; row < rows; ++row) {
      const std::string& token = index.shards[s][row];
      require(seen.insert(token).second, "{}: scene {} appears twice in index.json", dir, token);
      tokens_.push_back(token);
      location_.emplace_back(int(s), row);
    }
    shards_.push_back(std::move(shard));
  }
}

CachedBatch QueryCache::batch(const std::vector<int64_t>& samples) const {
  require(!samples.empty(), "query cache {}: empty batch", dir_);
  std::vector<std::vector<torch::Tensor>> rows(kFields);
  for (int64_t i : samples) {
    require(i >= 0 && i < size(), "query cache {}: sample {} is outside [0, {})", dir_, i, size());
    const auto [shard, row] = location_[i];
    for (int f = 0; f < kFields; ++f)
      if (stored(layout_, f)) rows[f].push_back(shards_[shard]->read_rows(field_name(f), row, 1, torch::kFloat));
  }
  CachedBatch batch;
  for (int g = 0; g < kQueryGroups; ++g)
    if (stored(layout_, g)) batch.inputs.states.groups[g] = torch::cat(rows[g]);
  batch.inputs.status = torch::cat(rows[kStatus]);
  batch.inputs.history = torch::cat(rows[kHistory]);
  batch.future = torch::cat(rows[kFuture]);
  return batch;
}

void sample_cache(planner::SGDrivePlanner& model, const QueryCache& cache, int64_t batch_size, uint64_t seed,
                  const std::function<void(int64_t first, const CachedBatch& batch, const torch::Tensor& plans)>& use) {
  torch::NoGradGuard no_grad;
  at::Generator generator = at::detail::createCPUGenerator(seed);
  for (int64_t first = 0; first < cache.size(); first += batch_size) {
    std::vector<int64_t> samples(size_t(std::min(batch_size, cache.size() - first)));
    std::iota(samples.begin(), samples.end(), first);
    const CachedBatch batch = cache.batch(samples);
    use(first, batch, model->sample(batch.inputs, generator).contiguous());
  }
}

}  // namespace sgdrive
