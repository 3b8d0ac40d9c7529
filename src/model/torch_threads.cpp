#include "model/torch_threads.h"

#include <torch/torch.h>

namespace sgdrive {

void use_one_intra_op_thread() { torch::set_num_threads(1); }

}  // namespace sgdrive
