// The ranks of a distributed job on PyTorch's c10d: rendezvous through a TCPStore at MASTER_ADDR:
// MASTER_PORT (common/rank_environment.h), collectives on a Gloo process group, and the few of them
// training needs. A process outside a job is a group of one, whose collectives do nothing.
//
// Every collective has a timeout (SGDRIVE_DIST_TIMEOUT seconds, default 1800 as torch's): a rank
// that dies or hangs makes the others fail with an Error naming the collective, not wait forever.
#pragma once

#include <torch/torch.h>

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/rank_environment.h"
#include "train/job.h"

namespace sgdrive {

class ProcessGroup {
 public:
  // The job this process belongs to, joined on first use from the environment.
  static ProcessGroup& world();

  explicit ProcessGroup(const RankEnvironment& env);

  int rank() const { return env_.rank; }
  int size() const { return env_.world_size; }
  bool main() const { return env_.rank == 0; }  // the rank that writes logs, checkpoints and reports
  const RankEnvironment& environment() const { return env_; }

  // Each parameter's gradient replaced by its mean over the ranks (DDP's all-reduce, in buckets of
  // at most 25 MB, DDP's bucket_cap_mb). A parameter without a gradient on every rank keeps none;
  // one with a gradient on some ranks only counts zeros for the others.
  // Returns the time spent in the collectives and the gradient bytes all-reduced.
  struct Traffic {
    double seconds = 0;
    int64_t bytes = 0;
  };
  Traffic average_gradients(const std::vector<torch::Tensor>& params);
  // Each of `parts` (1-D, contiguous, of one dtype and the same lengths on every rank) overwritten
  // on every rank by rank `root`'s, in buckets of at most 25 MB. Returns the time and the bytes.
  Traffic broadcast(const std::vector<torch::Tensor>& parts, int root);
  // The sum over ranks of each value, and the mean (the logged losses).
  std::vector<double> sum(const std::vector<double>& values);
  std::vector<double> mean(const std::vector<double>& values);
  // Every rank's values (the same count on each), in rank order.
  std::vector<std::vector<int64_t>> all_gather(const std::vector<int64_t>& values);
  // Waits for every rank; `timeout` overrides the group's (e.g. while rank 0 alone builds a cache).
  void barrier(std::chrono::milliseconds timeout = std::chrono::milliseconds(0));
  // Rank 0 receives every rank's `payload` in rank order (the other ranks get an empty list),
  // through the job's TCPStore under `key`, which names one exchange. The wait is the group's timeout.
  std::vector<std::string> gather_on_main(const std::string& key, const std::string& payload);
  // Runs `setup` on rank 0 and then, once rank 0 is done, on the other ranks: for the steps that
  // write a run's files where they are missing and read them otherwise, so that the others only read.
  void main_first(const std::function<void()>& setup);
  // Error unless every rank holds the same bytes in `model`'s parameters and buffers as rank 0.
  void require_same_weights(torch::nn::Module& model, const std::string& what);

 private:
  struct Backend;
  RankEnvironment env_;
  std::shared_ptr<Backend> backend_;  // null for a group of one
};

// The rows [begin, end) of a batch of `batch` rows this rank computes: contiguous, equal shares.
// A batch that does not divide evenly among the ranks is an Error naming `what`.
RowRange rank_rows(const ProcessGroup& group, int64_t batch, const std::string& what);

}  // namespace sgdrive
