#include "model/vlm/safetensors.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/error.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "safetensors data is little-endian");

namespace sgdrive::vlm {
namespace fs = std::filesystem;

namespace {

// A header larger than this is corrupt, not a checkpoint (the Rust reference caps it at 100 MB).
constexpr uint64_t kMaxHeaderBytes = 100ull << 20;

// The dtype names of the safetensors format that this loader does not convert.
const char* const kOtherDtypes[] = {"BOOL", "U8",  "I8",  "I16", "U16",     "I32",
                                    "U32",  "I64", "U64", "F64", "F8_E4M3", "F8_E5M2"};

StDtype parse_dtype(const std::string& name, const std::string& path, const std::string& tensor) {
  if (name == "BF16") return StDtype::BF16;
  if (name == "F16") return StDtype::F16;
  if (name == "F32") return StDtype::F32;
  for (const char* other : kOtherDtypes)
    if (name == other)
      fail("{}: tensor '{}' has dtype {}, which is not supported (BF16, F16, F32 are)", path, tensor, name);
  fail("{}: tensor '{}' has unknown dtype '{}'", path, tensor, name);
}

StDtype dtype_of(const torch::Tensor& t, const std::string& path, const std::string& name) {
  switch (t.scalar_type()) {
    case torch::kBFloat16:
      return StDtype::BF16;
    case torch::kHalf:
      return StDtype::F16;
    case torch::kFloat:
      return StDtype::F32;
    default:
      fail("{}: tensor '{}' has dtype {}; safetensors files are written as BF16, F16 or F32", path, name,
           c10::toString(t.scalar_type()));
  }
}

// Reads exactly `size` bytes at `offset`; false on a short read (the file shrank or is truncated).
bool pread_all(int fd, void* buffer, uint64_t size, uint64_t offset) {
  char* out = static_cast<char*>(buffer);
  while (size > 0) {
    ssize_t got = ::pread(fd, out, size, static_cast<off_t>(offset));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return false;
    out += got;
    size -= static_cast<uint64_t>(got);
    offset += static_cast<uint64_t>(got);
  }
  return true;
}

uint64_t read_u64(const nlohmann::json& value, const std::string& what) {
  if (!value.is_number_unsigned()) fail("{} must be a non-negative integer", what);
  return value.get<uint64_t>();
}

TensorEntry parse_entry(const std::string& name, const nlohmann::json& info, const std::string& path) {
  std::string where = fmt::format("{}: tensor '{}'", path, name);
  if (!info.is_object()) fail("{}: header entry is not an object", where);
  for (const char* key : {"dtype", "shape", "data_offsets"})
    if (!info.contains(key)) fail("{}: header entry lacks '{}'", where, key);
  if (!info["dtype"].is_string()) fail("{}: 'dtype' is not a string", where);
  const nlohmann::json& shape = info["shape"];
  const nlohmann::json& offsets = info["data_offsets"];
  if (!shape.is_array()) fail("{}: 'shape' is not an array", where);
  if (!offsets.is_array() || offsets.size() != 2) fail("{}: 'data_offsets' is not a [begin, end] pair", where);

  TensorEntry e;
  e.name = name;
  e.dtype = parse_dtype(info["dtype"].get<std::string>(), path, name);
  unsigned __int128 bytes = dtype_bytes(e.dtype);
  for (const nlohmann::json& d : shape) {
    uint64_t dim = read_u64(d, where + ": every 'shape' entry");
    require(dim < (1ull << 62), "{}: shape dimension {} is too large", where, dim);
    e.shape.push_back(static_cast<int64_t>(dim));
    bytes *= dim;
    require(bytes < (static_cast<unsigned __int128>(1) << 64), "{}: shape is too large", where);
  }
  e.begin = read_u64(offsets[0], where + ": 'data_offsets'");
  e.end = read_u64(offsets[1], where + ": 'data_offsets'");
  require(e.begin <= e.end, "{}: data_offsets [{}, {}] end before they begin", where, e.begin, e.end);
  require(e.end - e.begin == static_cast<uint64_t>(bytes), "{}: data_offsets [{}, {}] span {} bytes but {} {} needs {}",
          where, e.begin, e.end, e.end - e.begin, dtype_name(e.dtype), shape.dump(), static_cast<uint64_t>(bytes));
  return e;
}

std::string header_json(const TensorMap& tensors, const Metadata& metadata, const std::string& path) {
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!metadata.empty()) header["__metadata__"] = metadata;
  uint64_t offset = 0;
  for (const auto& [name, t] : tensors) {
    require(name != "__metadata__", "{}: '__metadata__' cannot name a tensor", path);
    StDtype dtype = dtype_of(t, path, name);
    uint64_t bytes = static_cast<uint64_t>(t.numel()) * dtype_bytes(dtype);
    header[name] = {
        {"dtype", dtype_name(dtype)}, {"shape", t.sizes().vec()}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text = header.dump();
  // Pad with spaces so the data section starts 8-byte aligned, as the reference writer does.
  text.append((8 - text.size() % 8) % 8, ' ');
  return text;
}

}  // namespace

const char* dtype_name(StDtype dtype) {
  switch (dtype) {
    case StDtype::BF16:
      return "BF16";
    case StDtype::F16:
      return "F16";
    case StDtype::F32:
      return "F32";
  }
  return "?";
}

int dtype_bytes(StDtype dtype) { return dtype == StDtype::F32 ? 4 : 2; }

torch::ScalarType to_scalar_type(StDtype dtype) {
  switch (dtype) {
    case StDtype::BF16:
      return torch::kBFloat16;
    case StDtype::F16:
      return torch::kHalf;
    case StDtype::F32:
      return torch::kFloat;
  }
  return torch::kFloat;
}

SafetensorsFile::SafetensorsFile(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) fail("{}: cannot open safetensors file ({})", path, std::strerror(errno));
  try {
    struct stat st {};
    require(::fstat(fd_, &st) == 0 && S_ISREG(st.st_mode), "{}: not a regular file", path);
    const uint64_t file_size = static_cast<uint64_t>(st.st_size);
    require(file_size >= 8, "{}: {} bytes is too short for a safetensors file", path, file_size);
    uint8_t length_bytes[8];
    require(pread_all(fd_, length_bytes, 8, 0), "{}: cannot read the header length", path);
    uint64_t header_size = 0;
    for (int i = 7; i >= 0; --i) header_size = (header_size << 8) | length_bytes[i];
    require(header_size <= file_size - 8,
            "{}: header length {} exceeds the {} bytes that follow it (truncated or not a "
            "safetensors file)",
            path, header_size, file_size - 8);
    require(header_size <= kMaxHeaderBytes, "{}: header length {} is implausibly large", path, header_size);
    std::string text(header_size, '\0');
    require(pread_all(fd_, text.data(), header_size, 8), "{}: cannot read the header", path);
    data_start_ = 8 + header_size;
    const uint64_t data_size = file_size - data_start_;

    const nlohmann::json header = parse_json(text, path + ": header");
    require(header.is_object(), "{}: header is not a JSON object", path);
    for (const auto& [name, info] : header.items()) {
      if (name == "__metadata__") {
        require(info.is_object(), "{}: '__metadata__' is not an object", path);
        for (const auto& [key, value] : info.items()) {
          require(value.is_string(), "{}: '__metadata__' value of '{}' is not a string", path, key);
          metadata_[key] = value.get<std::string>();
        }
        continue;
      }
      TensorEntry e = parse_entry(name, info, path);
      require(e.end <= data_size,
              "{}: tensor '{}' data_offsets [{}, {}] run past the {}-byte data section (file "
              "truncated?)",
              path, name, e.begin, e.end, data_size);
      entries_[name] = std::move(e);
    }

    std::vector<const TensorEntry*> by_offset;
    for (const auto& [name, e] : entries_) by_offset.push_back(&e);
    std::sort(by_offset.begin(), by_offset.end(), [](const TensorEntry* a, const TensorEntry* b) {
      return a->begin != b->begin ? a->begin < b->begin : a->end < b->end;
    });
    for (size_t i = 1; i < by_offset.size(); ++i)
      require(by_offset[i]->begin >= by_offset[i - 1]->end, "{}: tensors '{}' [{}, {}] and '{}' [{}, {}] overlap", path,
              by_offset[i - 1]->name, by_offset[i - 1]->begin, by_offset[i - 1]->end, by_offset[i]->name,
              by_offset[i]->begin, by_offset[i]->end);
  } catch (...) {
    ::close(fd_);
    throw;
  }
}

SafetensorsFile::~SafetensorsFile() { ::close(fd_); }

const TensorEntry& SafetensorsFile::entry(const std::string& name) const {
  auto it = entries_.find(name);
  if (it == entries_.end()) fail("{}: no tensor named '{}'", path_, name);
  return it->second;
}

void SafetensorsFile::require_finite(const torch::Tensor& t, const std::string& name) const {
  require(torch::isfinite(t).all().item<bool>(), "{}: tensor '{}' holds NaN or infinite values (diverged or damaged)",
          path_, name);
}

torch::Tensor SafetensorsFile::read(const std::string& name, std::optional<torch::ScalarType> dtype) const {
  const TensorEntry& e = entry(name);
  torch::Tensor t = torch::empty(e.shape, torch::dtype(to_scalar_type(e.dtype)));
  require(pread_all(fd_, t.data_ptr(), e.end - e.begin, data_start_ + e.begin),
          "{}: tensor '{}' could not be read (file truncated?)", path_, name);
  require_finite(t, name);
  if (dtype && *dtype != t.scalar_type()) t = t.to(*dtype);
  return t;
}

torch::Tensor SafetensorsFile::read_rows(const std::string& name, int64_t first, int64_t count,
                                         std::optional<torch::ScalarType> dtype) const {
  const TensorEntry& e = entry(name);
  const int64_t rows = e.shape.empty() ? 0 : e.shape[0];
  require(first >= 0 && count >= 0 && first + count <= rows, "{}: tensor '{}' has {} rows, not rows [{}, {})", path_,
          name, rows, first, first + count);
  std::vector<int64_t> shape = e.shape;
  shape[0] = count;
  torch::Tensor t = torch::empty(shape, torch::dtype(to_scalar_type(e.dtype)));
  const uint64_t row_bytes = rows > 0 ? (e.end - e.begin) / uint64_t(rows) : 0;
  require(pread_all(fd_, t.data_ptr(), row_bytes * uint64_t(count), data_start_ + e.begin + row_bytes * uint64_t(first)),
          "{}: tensor '{}' could not be read (file truncated?)", path_, name);
  require_finite(t, name);
  if (dtype && *dtype != t.scalar_type()) t = t.to(*dtype);
  return t;
}

Checkpoint Checkpoint::open(const std::string& path) {
  std::string file = path;
  if (fs::is_directory(path)) {
    bool has_index = fs::exists(fs::path(path) / "model.safetensors.index.json");
    bool has_single = fs::exists(fs::path(path) / "model.safetensors");
    require(has_index || has_single, "{}: holds neither model.safetensors nor model.safetensors.index.json", path);
    require(!(has_index && has_single), "{}: holds both model.safetensors and model.safetensors.index.json; remove one",
            path);
    file = (fs::path(path) / (has_index ? "model.safetensors.index.json" : "model.safetensors")).string();
  }
  Checkpoint ckpt;
  ckpt.path_ = file;
  if (file.size() < 5 || file.compare(file.size() - 5, 5, ".json") != 0) {
    ckpt.shards_.push_back(std::make_shared<SafetensorsFile>(file));
    for (const auto& [name, e] : ckpt.shards_[0]->entries()) ckpt.shard_of_[name] = ckpt.shards_[0].get();
    return ckpt;
  }

  nlohmann::json index = read_json_file(file);
  require(index.is_object() && index.contains("weight_map") && index["weight_map"].is_object(),
          "{}: index lacks a 'weight_map' object", file);
  std::map<std::string, std::shared_ptr<SafetensorsFile>> opened;
  for (const auto& [name, shard] : index["weight_map"].items()) {
    require(shard.is_string(), "{}: weight_map entry '{}' is not a file name", file, name);
    std::string shard_path = (fs::path(file).parent_path() / shard.get<std::string>()).string();
    auto& opened_shard = opened[shard_path];
    if (!opened_shard) {
      opened_shard = std::make_shared<SafetensorsFile>(shard_path);
      ckpt.shards_.push_back(opened_shard);
    }
    require(opened_shard->entries().count(name) > 0, "{}: weight_map puts tensor '{}' in {}, which does not hold it",
            file, name, shard_path);
    ckpt.shard_of_[name] = opened_shard.get();
  }
  require(!ckpt.shards_.empty(), "{}: weight_map is empty", file);
  return ckpt;
}

std::vector<std::string> Checkpoint::names() const {
  std::vector<std::string> out;
  for (const auto& [name, shard] : shard_of_) out.push_back(name);
  return out;
}

const TensorEntry& Checkpoint::entry(const std::string& name) const {
  auto it = shard_of_.find(name);
  if (it == shard_of_.end()) fail("{}: no tensor named '{}'", path_, name);
  return it->second->entry(name);
}

torch::Tensor Checkpoint::read(const std::string& name, std::optional<torch::ScalarType> dtype) const {
  auto it = shard_of_.find(name);
  if (it == shard_of_.end()) fail("{}: no tensor named '{}'", path_, name);
  return it->second->read(name, dtype);
}

const Metadata& Checkpoint::metadata() const { return shards_.front()->metadata(); }

void write_safetensors(const std::string& path, const TensorMap& tensors, const Metadata& metadata) {
  std::string header = header_json(tensors, metadata, path);
  AtomicPath out(path);
  {
    std::ofstream f(out.temp_path(), std::ios::binary);
    if (!f) fail("{}: cannot create file ({})", path, std::strerror(errno));
    uint8_t length_bytes[8];
    for (int i = 0; i < 8; ++i) length_bytes[i] = static_cast<uint8_t>(header.size() >> (8 * i));
    f.write(reinterpret_cast<const char*>(length_bytes), 8);
    f.write(header.data(), static_cast<std::streamsize>(header.size()));
    for (const auto& [name, t] : tensors) {
      torch::Tensor data = t.detach().to(torch::kCPU).contiguous();
      f.write(static_cast<const char*>(data.data_ptr()), static_cast<std::streamsize>(data.nbytes()));
    }
    if (!f) fail("{}: write failed ({})", path, std::strerror(errno));
  }
  out.commit();
}

std::string write_checkpoint(const std::string& folder, const TensorMap& tensors, uint64_t max_shard_bytes,
                             const Metadata& metadata) {
  require(max_shard_bytes > 0, "{}: the maximum shard size must be positive", folder);
  std::vector<TensorMap> shards(1);
  uint64_t shard_bytes = 0, total_bytes = 0;
  for (const auto& [name, t] : tensors) {
    uint64_t bytes = t.nbytes();
    if (!shards.back().empty() && shard_bytes + bytes > max_shard_bytes) {
      shards.emplace_back();
      shard_bytes = 0;
    }
    shards.back()[name] = t;
    shard_bytes += bytes;
    total_bytes += bytes;
  }
  fs::create_directories(folder);
  const fs::path single = fs::path(folder) / "model.safetensors";
  const fs::path index = fs::path(folder) / "model.safetensors.index.json";
  std::error_code ec;
  if (shards.size() == 1) {
    write_safetensors(single.string(), tensors, metadata);
    fs::remove(index, ec);  // an older sharded save would make the folder ambiguous
    return single.string();
  }
  nlohmann::ordered_json weight_map = nlohmann::ordered_json::object();
  for (size_t i = 0; i < shards.size(); ++i) {
    std::string file = fmt::format("model-{:05d}-of-{:05d}.safetensors", i + 1, shards.size());
    write_safetensors((fs::path(folder) / file).string(), shards[i], metadata);
    for (const auto& [name, t] : shards[i]) weight_map[name] = file;
  }
  nlohmann::ordered_json index_json = {{"metadata", {{"total_size", total_bytes}}}, {"weight_map", weight_map}};
  write_file_atomic(index.string(), index_json.dump(2) + "\n");
  fs::remove(single, ec);
  return index.string();
}

}  // namespace sgdrive::vlm
