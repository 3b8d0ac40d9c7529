#include "train/job.h"

#include "train/process_group.h"

namespace sgdrive {

JobPlace job_place() {
  const ProcessGroup& group = ProcessGroup::world();
  return {group.rank(), group.size()};
}

std::vector<std::string> gather_on_main(const std::string& key, const std::string& payload) {
  return ProcessGroup::world().gather_on_main(key, payload);
}

}  // namespace sgdrive
