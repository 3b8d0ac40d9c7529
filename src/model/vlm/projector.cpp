#include "model/vlm/projector.h"

#include "common/error.h"

namespace sgdrive::vlm {

torch::Tensor pixel_shuffle_v2(const torch::Tensor& f, int64_t s) {
  const int64_t B = f.size(0), rows = f.size(1), columns = f.size(2), C = f.size(3);
  require(rows % s == 0 && columns % s == 0, "pixel shuffle: a {}×{} grid is not divisible by {}", rows, columns, s);
  return f.view({B, rows / s, s, columns / s, s, C})  // b, R, j, C', k, ch
      .permute({0, 1, 3, 2, 4, 5})                    // b, R, C', j, k, ch
      .reshape({B, (rows / s) * (columns / s), s * s * C});
}

torch::nn::Sequential make_projector(const VlmConfig& c) {
  const int64_t in = c.shuffled_width(), hidden = c.llm.hidden;
  return torch::nn::Sequential(
      torch::nn::LayerNorm(torch::nn::LayerNormOptions({in}).eps(c.projector.ln_eps)), torch::nn::Linear(in, hidden),
      torch::nn::GELU(), torch::nn::Linear(hidden, hidden));
}

}  // namespace sgdrive::vlm
