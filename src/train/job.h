// A distributed job as the torch-free commands see it: this process's place in it and the one
// exchange they need. The c10d side is train/process_group.h.
#pragma once

#include <string>
#include <vector>

namespace sgdrive {

struct JobPlace {
  int rank = 0, size = 1;
  bool main() const { return rank == 0; }
};
JobPlace job_place();

// Rank 0 receives every rank's payload in rank order; the other ranks get an empty list. `key`
// names the exchange; a one-process job returns {payload}.
std::vector<std::string> gather_on_main(const std::string& key, const std::string& payload);

}  // namespace sgdrive
