// Parallel loops over independent items. Work is handed out item by item, and each item writes
// only its own result slot, so results never depend on the thread count.
#pragma once

#include <cstddef>
#include <functional>

namespace sgdrive {

// Number of worker threads to use when the user passes 0 ("all cores").
int resolve_threads(int requested);

// Calls body(i) for i in [0, n) on up to `threads` threads. The first exception thrown by any
// item is rethrown here after all workers stopped; remaining items are skipped.
void parallel_for(size_t n, int threads, const std::function<void(size_t)>& body);

}  // namespace sgdrive
