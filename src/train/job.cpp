#include "train/job.h"

#include "train/process_group.h"

namespace sgdrive {

JobPlace job_place() {
  const ProcessGroup& group = ProcessGroup::world();
  return {group.rank(), group.size()};
}

RowRange contiguous_share(int64_t n, int rank, int ranks) { return {n * rank / ranks, n * (rank + 1) / ranks}; }

std::vector<std::string> gather_on_main(const std::string& key, const std::string& payload) {
  return ProcessGroup::world().gather_on_main(key, payload);
}

}  // namespace sgdrive
