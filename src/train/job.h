// A distributed job as the torch-free commands see it: this process's place in it and the one
// exchange they need. The c10d side is train/process_group.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sgdrive {

struct JobPlace {
  int rank = 0, size = 1;
  bool main() const { return rank == 0; }
};
JobPlace job_place();

// Rank `rank`'s contiguous share [begin, end) of `n` items (rows, scenes) split over `ranks`: the
// ranks' shares in rank order make 0 .. n-1, and differ in size by at most one.
struct RowRange {
  int64_t begin = 0, end = 0;
  int64_t size() const { return end - begin; }
};
RowRange contiguous_share(int64_t n, int rank, int ranks);

// Rank 0 receives every rank's payload in rank order; the other ranks get an empty list. `key`
// names the exchange; a one-process job returns {payload}.
std::vector<std::string> gather_on_main(const std::string& key, const std::string& payload);

}  // namespace sgdrive
