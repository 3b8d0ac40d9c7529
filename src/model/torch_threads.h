// How sgdrive spreads libtorch work over the cores.
#pragma once

namespace sgdrive {

// One intra-op (OpenMP) thread for libtorch. The matmuls, most of every step, still use all cores
// in OpenBLAS's own threads; a second OpenMP thread only spins against those. On 2 cores it made
// every CPU step 2–10× slower: tiny planner step 154 vs 48 ms, ego-MLP step 138 vs 12 ms, tiny
// plan frame 146 vs 76 ms (`sgdrive bench plan --threads 2` vs `--threads 1`). Where scenes are
// independent (evaluation, the query cache), the callers run them on parallel threads instead.
void use_one_intra_op_thread();

}  // namespace sgdrive
