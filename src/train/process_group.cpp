#include "train/process_group.h"

#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <cstring>
#include <map>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "common/error.h"

namespace sgdrive {
namespace {

// FNV-1a over the bytes of every parameter and buffer, in name order.
int64_t weights_checksum(torch::nn::Module& model) {
  uint64_t hash = 1469598103934665603ull;
  auto add = [&](const torch::Tensor& t) {
    const torch::Tensor bytes = t.detach().to(torch::kCPU).contiguous();
    const auto* p = static_cast<const unsigned char*>(bytes.data_ptr());
    for (size_t i = 0, n = size_t(bytes.numel()) * bytes.element_size(); i < n; ++i)
      hash = (hash ^ p[i]) * 1099511628211ull;
  };
  for (const auto& p : model.named_parameters()) add(p.value());
  for (const auto& b : model.named_buffers()) add(b.value());
  return static_cast<int64_t>(hash);
}

}  // namespace

struct ProcessGroup::Backend {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
  std::chrono::milliseconds timeout;
};

ProcessGroup& ProcessGroup::world() {
  static ProcessGroup group(rank_environment());
  return group;
}

ProcessGroup::ProcessGroup(const RankEnvironment& env) : env_(env) {
  if (!env.distributed()) return;
  const std::chrono::milliseconds timeout(static_cast<int64_t>(env.timeout_s * 1000));
  backend_ = std::make_shared<Backend>();
  backend_->timeout = timeout;
  try {
    c10d::TCPStoreOptions store;
    store.port = static_cast<uint16_t>(env.master_port);
    store.isServer = env.rank == 0;
    store.numWorkers = static_cast<size_t>(env.world_size);
    store.waitWorkers = true;
    store.timeout = timeout;
    backend_->store = c10::make_intrusive<c10d::TCPStore>(env.master_addr, store);
    auto options = c10d::ProcessGroupGloo::Options::create(timeout);
    // GLOO_SOCKET_IFNAME as torch reads it; a one-node job talks over loopback.
    const std::optional<std::string> interface = process_env("GLOO_SOCKET_IFNAME");
    if (interface)
      options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(*interface));
    else if (env.local_world_size == env.world_size)
      options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    else
      options->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    options->threads = 2;
    backend_->group = c10::make_intrusive<c10d::ProcessGroupGloo>(backend_->store, env.rank, env.world_size, options);
  } catch (const std::exception& e) {
    fail("rank {} of {}: cannot join the job at {}:{} (MASTER_ADDR, MASTER_PORT): {}", env.rank, env.world_size,
         env.master_addr, env.master_port, e.what());
  }
  spdlog::info("rank {} of {} joined the job at {}:{} (Gloo)", env.rank, env.world_size, env.master_addr,
               env.master_port);
}

namespace {

// Runs a collective and waits for it; any failure (a peer gone, the timeout) becomes an Error.
template <typename Start>
void run_collective(const ProcessGroup& g, const char* what, Start start) {
  try {
    start()->wait();
  } catch (const std::exception& e) {
    fail("rank {} of {}: {} failed (another rank failed, or the collective timed out; SGDRIVE_DIST_TIMEOUT): {}",
         g.rank(), g.size(), what, e.what());
  }
}

}  // namespace

namespace {

// DDP's bucket_cap_mb.
constexpr int64_t kBucketBytes = int64_t(25) << 20;

int64_t bytes(const torch::Tensor& t) { return t.numel() * t.element_size(); }

// Consecutive runs of `tensors` of one dtype and device and at most kBucketBytes (or one tensor):
// each bucket is [begin, end) of the list.
std::vector<std::pair<size_t, size_t>> buckets(const std::vector<torch::Tensor>& tensors) {
  std::vector<std::pair<size_t, size_t>> out;
  for (size_t begin = 0; begin < tensors.size();) {
    size_t end = begin;
    int64_t size = 0;
    while (end < tensors.size() && tensors[end].scalar_type() == tensors[begin].scalar_type() &&
           tensors[end].device() == tensors[begin].device() &&
           (end == begin || size + bytes(tensors[end]) <= kBucketBytes))
      size += bytes(tensors[end++]);
    out.emplace_back(begin, end);
    begin = end;
  }
  return out;
}

// The tensors [begin, end) laid end to end, and the copy back.
torch::Tensor flatten(const std::vector<torch::Tensor>& tensors, std::pair<size_t, size_t> range) {
  std::vector<torch::Tensor> flat_parts;
  for (size_t i = range.first; i < range.second; ++i) flat_parts.push_back(tensors[i].reshape(-1));
  return torch::cat(flat_parts);
}
void unflatten(const torch::Tensor& flat, const std::vector<torch::Tensor>& tensors, std::pair<size_t, size_t> range) {
  int64_t at = 0;
  for (size_t i = range.first; i < range.second; ++i) {
    tensors[i].copy_(flat.narrow(0, at, tensors[i].numel()).view_as(tensors[i]));
    at += tensors[i].numel();
  }
}

}  // namespace

ProcessGroup::Traffic ProcessGroup::average_gradients(const std::vector<torch::Tensor>& params) {
  Traffic traffic;
  if (!backend_) return traffic;
  const auto start = std::chrono::steady_clock::now();
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> has = {torch::zeros({int64_t(params.size())})};
  auto flags = has[0].accessor<float, 1>();
  for (size_t i = 0; i < params.size(); ++i) flags[int64_t(i)] = params[i].grad().defined() ? 1.0f : 0.0f;
  run_collective(*this, "all-reduce of which parameters have gradients",
                 [&] { return backend_->group->allreduce(has); });
  std::vector<torch::Tensor> grads;
  for (size_t i = 0; i < params.size(); ++i) {
    if (flags[int64_t(i)] == 0) continue;
    torch::Tensor p = params[i];
    if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
    grads.push_back(p.grad());
  }
  for (const auto& range : buckets(grads)) {
    std::vector<torch::Tensor> bucket = {flatten(grads, range)};
    run_collective(*this, "all-reduce of the gradients", [&] { return backend_->group->allreduce(bucket); });
    bucket[0].div_(size());
    unflatten(bucket[0], grads, range);
    traffic.bytes += bytes(bucket[0]);
  }
  traffic.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return traffic;
}

ProcessGroup::Traffic ProcessGroup::broadcast(const std::vector<torch::Tensor>& parts, int root) {
  Traffic traffic;
  if (!backend_) return traffic;
  const auto start = std::chrono::steady_clock::now();
  torch::NoGradGuard no_grad;
  for (const auto& range : buckets(parts)) {
    std::vector<torch::Tensor> bucket = {flatten(parts, range)};  // the root's; overwritten elsewhere
    c10d::BroadcastOptions options;
    options.rootRank = root;
    run_collective(*this, "broadcast", [&] { return backend_->group->broadcast(bucket, options); });
    if (rank() != root) unflatten(bucket[0], parts, range);
    traffic.bytes += bytes(bucket[0]);
  }
  traffic.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return traffic;
}

std::vector<double> ProcessGroup::sum(const std::vector<double>& values) {
  if (!backend_ || values.empty()) return values;
  std::vector<torch::Tensor> t = {torch::tensor(values, torch::kDouble)};
  run_collective(*this, "all-reduce of a sum", [&] { return backend_->group->allreduce(t); });
  return std::vector<double>(t[0].data_ptr<double>(), t[0].data_ptr<double>() + values.size());
}

std::vector<double> ProcessGroup::mean(const std::vector<double>& values) {
  std::vector<double> out = sum(values);
  for (double& v : out) v /= size();
  return out;
}

std::vector<std::vector<int64_t>> ProcessGroup::all_gather(const std::vector<int64_t>& values) {
  if (!backend_) return {values};
  const int64_t n = int64_t(values.size());
  std::vector<torch::Tensor> input = {torch::tensor(values, torch::kLong)};
  std::vector<std::vector<torch::Tensor>> output(1);
  for (int r = 0; r < size(); ++r) output[0].push_back(torch::zeros({n}, torch::kLong));
  run_collective(*this, "all-gather", [&] { return backend_->group->allgather(output, input); });
  std::vector<std::vector<int64_t>> all;
  for (const torch::Tensor& t : output[0]) all.emplace_back(t.data_ptr<int64_t>(), t.data_ptr<int64_t>() + n);
  return all;
}

void ProcessGroup::barrier(std::chrono::milliseconds timeout) {
  if (!backend_) return;
  c10d::BarrierOptions options;
  options.timeout = timeout.count() > 0 ? timeout : backend_->timeout;
  run_collective(*this, "barrier", [&] { return backend_->group->barrier(options); });
}

std::vector<std::string> ProcessGroup::gather_on_main(const std::string& key, const std::string& payload) {
  if (!backend_) return {payload};
  const std::string prefix = "sgdrive/" + key + "/";
  try {
    backend_->store->set(prefix + std::to_string(rank()), std::vector<uint8_t>(payload.begin(), payload.end()));
    if (!main()) return {};
    std::vector<std::string> all;
    for (int r = 0; r < size(); ++r) {
      const std::vector<uint8_t> bytes = backend_->store->get(prefix + std::to_string(r));
      all.emplace_back(bytes.begin(), bytes.end());
      backend_->store->deleteKey(prefix + std::to_string(r));
    }
    return all;
  } catch (const std::exception& e) {
    fail("rank {} of {}: gathering '{}' failed (another rank failed, or it timed out; SGDRIVE_DIST_TIMEOUT): {}",
         rank(), size(), key, e.what());
  }
}

void ProcessGroup::main_first(const std::function<void()>& setup) {
  if (main()) setup();
  barrier();
  if (!main()) setup();
}

void ProcessGroup::require_same_weights(torch::nn::Module& model, const std::string& what) {
  if (!backend_) return;
  const std::vector<std::vector<int64_t>> sums = all_gather({weights_checksum(model)});
  std::vector<int> differ;
  for (int r = 1; r < size(); ++r)
    if (sums[size_t(r)] != sums[0]) differ.push_back(r);
  require(differ.empty(),
          "{}: rank(s) {} start from other weights than rank 0 (checksums of every parameter and buffer "
          "differ): every rank must build or load the same model",
          what, fmt::join(differ, ", "));
}

RowRange rank_rows(const ProcessGroup& group, int64_t batch, const std::string& what) {
  require(batch % group.size() == 0, "{}: a batch of {} does not split evenly over {} ranks", what, batch,
          group.size());
  return contiguous_share(batch, group.rank(), group.size());
}

}  // namespace sgdrive
