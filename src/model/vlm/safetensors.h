// safetensors checkpoint files (docs/reference/internvl3.md §5.1): one file or a sharded set indexed by
// `model.safetensors.index.json`. Layout of a file: 8-byte little-endian header length N, N bytes
// of JSON {name: {dtype, shape, data_offsets: [begin, end]}, "__metadata__": {str: str}}, then the
// raw little-endian tensor data (offsets count from the start of that data section).
//
//   Checkpoint ckpt = Checkpoint::open("InternVL3-2B/");          // file, index.json or folder
//   torch::Tensor w = ckpt.read("mlp1.1.weight", torch::kFloat32);
//   write_safetensors("out.safetensors", {{"w", w}}, {{"format", "pt"}});
//
// Every problem with a file (bad header, offsets out of range or overlapping, truncated data,
// unsupported dtype, missing shard) is an sgdrive::Error naming the file and the tensor.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace sgdrive::vlm {

// The dtypes a checkpoint may hold (§5.1: InternVL3 stores BF16; F16/F32 for other writers).
enum class StDtype { BF16, F16, F32 };

const char* dtype_name(StDtype dtype);
int dtype_bytes(StDtype dtype);
torch::ScalarType to_scalar_type(StDtype dtype);

struct TensorEntry {
  std::string name;
  StDtype dtype = StDtype::F32;
  std::vector<int64_t> shape;
  uint64_t begin = 0, end = 0;  // byte range inside the data section
};

using TensorMap = std::map<std::string, torch::Tensor>;  // sorted by name, like the HF writer
using Metadata = std::map<std::string, std::string>;

// One .safetensors file: the header is parsed and validated on open; tensor data is read on demand
// with pread straight into the tensor's storage (a 4 GB file is never held in memory twice).
class SafetensorsFile {
 public:
  explicit SafetensorsFile(const std::string& path);
  ~SafetensorsFile();
  SafetensorsFile(const SafetensorsFile&) = delete;
  SafetensorsFile& operator=(const SafetensorsFile&) = delete;

  const std::string& path() const { return path_; }
  const Metadata& metadata() const { return metadata_; }
  const std::map<std::string, TensorEntry>& entries() const { return entries_; }
  const TensorEntry& entry(const std::string& name) const;  // fails naming file and tensor

  // The tensor in the file's dtype, or converted to `dtype` when given. A NaN or infinity in it is
  // an Error naming file and tensor: weights that diverged must not plan silently.
  torch::Tensor read(const std::string& name, std::optional<torch::ScalarType> dtype = std::nullopt) const;
  // Rows [first, first + count) along the first dimension only (a cache read of a few samples
  // from a large shard); rows outside the tensor are an Error naming file and tensor.
  torch::Tensor read_rows(const std::string& name, int64_t first, int64_t count,
                          std::optional<torch::ScalarType> dtype = std::nullopt) const;

 private:
  void require_finite(const torch::Tensor& t, const std::string& name) const;

  std::string path_;
  int fd_ = -1;
  uint64_t data_start_ = 0;  // 8 + header length
  Metadata metadata_;
  std::map<std::string, TensorEntry> entries_;
};

// A whole checkpoint: a single file or the shards named by an index's weight_map.
class Checkpoint {
 public:
  // `path` is a .safetensors file, a `*.safetensors.index.json`, or a folder holding
  // model.safetensors or model.safetensors.index.json.
  static Checkpoint open(const std::string& path);

  const std::string& path() const { return path_; }
  std::vector<std::string> names() const;  // sorted
  bool contains(const std::string& name) const { return shard_of_.count(name) > 0; }
  const TensorEntry& entry(const std::string& name) const;
  torch::Tensor read(const std::string& name, std::optional<torch::ScalarType> dtype = std::nullopt) const;
  const Metadata& metadata() const;  // of the first shard

 private:
  std::string path_;
  std::vector<std::shared_ptr<SafetensorsFile>> shards_;
  std::map<std::string, const SafetensorsFile*> shard_of_;
};

// Writes one file atomically; tensors must be BF16, F16 or F32 (CPU or not, any layout).
void write_safetensors(const std::string& path, const TensorMap& tensors, const Metadata& metadata = {});

// Writes `folder`/model.safetensors when everything fits in `max_shard_bytes`, otherwise shards
// model-0000i-of-0000n.safetensors (filled in name order, a new shard when the next tensor would
// overflow the current one, as the HF writer does) plus model.safetensors.index.json, written
// last so that a complete index implies complete shards. Returns the path to open.
std::string write_checkpoint(const std::string& folder, const TensorMap& tensors, uint64_t max_shard_bytes,
                             const Metadata& metadata = {});

}  // namespace sgdrive::vlm
