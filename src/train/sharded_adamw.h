// AdamW over the trainable parameters, with its moments kept whole on every rank or sharded over
// the ranks of a distributed job: ZeRO stage 1 (Rajbhandari et al., "ZeRO: Memory Optimizations
// Toward Training Trillion Parameter Models", 2020, §5.1, P_os).
//
// The trainable parameters are laid end to end as one flat vector and cut into one contiguous
// share per rank, of equal length (boundaries rounded to kShareAlignment elements), as DeepSpeed
// partitions its flat buffer. A rank keeps exp_avg and exp_avg_sq for its share only (8 bytes per
// element in fp32: AdamW's moments are the largest item of a run, twice the weights) and updates
// only its share; then every share is broadcast from its rank (share_updates), so each rank again
// holds all of the weights. Gradients stay whole and all-reduced (Gloo has no reduce-scatter in
// libtorch 1.13), which also keeps the clipping norm the whole model's.
//
// The update is torch::optim::AdamW's, applied to views of the shares: it is element-wise, and the
// share boundaries fall on whole vector blocks, so a sharded step gives the same bits as a whole one.
//
// The checkpoint layout (train/checkpoint.h) does not depend on the sharding: the moments are
// gathered whole onto rank 0 to be written (rank 0's memory during a save is the unsharded one's),
// and each rank reads its share back from the whole tensors, so a run resumes on any number of
// ranks, sharded or not.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <vector>

#include "model/vlm/safetensors.h"
#include "train/process_group.h"
#include "train/train_config.h"

namespace sgdrive {

// Share boundaries fall on multiples of this many elements (a multiple of every SIMD block ATen's
// element-wise kernels use), so no element moves between a kernel's vector body and its tail.
inline constexpr int64_t kShareAlignment = 64;

// Which share of the parameters this process updates: `rank` of `ranks`. {0, 1}: all of them.
struct ParameterShare {
  int rank = 0;
  int ranks = 1;
};

// AdamW's state in the checkpoint's layout: tensors optimizer.<param>.exp_avg / .exp_avg_sq in
// the parameter's shape, metadata optimizer.<param>.step (its update count).
struct OptimizerState {
  vlm::TensorMap tensors;
  vlm::Metadata metadata;
};

class ShardedAdamW {
 public:
  // `params` are `model`'s trainable parameters (contiguous), named by their module path.
  ShardedAdamW(const TrainConfig& config, const torch::nn::Module& model, const std::vector<torch::Tensor>& params,
               ParameterShare share = {});

  void set_lr(double lr);
  // As torch::optim::Optimizer::zero_grad in libtorch 1.13: defined gradients are zeroed in
  // place (a parameter that once had one keeps it, and AdamW keeps stepping it).
  void zero_grad();
  // This rank's share of the AdamW update, from the parameters' (averaged, clipped) gradients.
  void step();
  // Every rank's updated share broadcast to the others (collective; nothing with one share).
  ProcessGroup::Traffic share_updates(ProcessGroup& group);

  // Elements whose moments this rank keeps.
  int64_t share_elements() const;

  // The whole state on rank 0 of `group` (collective; empty on the other ranks). A parameter
  // never updated (no gradient yet: AdamW creates state lazily) has no entry.
  OptimizerState gather_state(ProcessGroup& group) const;
  // This rank's share of the state from a file in that layout. Every tensor and field is checked
  // against the parameters; an entry for a parameter not trained here is an Error naming it.
  void load_state(const vlm::SafetensorsFile& file);

 private:
  // A run of one parameter's elements inside one rank's share.
  struct Piece {
    size_t param = 0;        // index into params_
    int64_t offset = 0;      // first element, in the parameter's flat view
    int64_t length = 0;
    int owner = 0;           // the rank whose share holds it
    torch::Tensor view;      // the parameter's elements (shares its storage, no autograd)
  };
  std::vector<const Piece*> owned_pieces() const;
  // The moments and step of a piece this rank owns; undefined tensors when it was never updated.
  struct PieceState {
    torch::Tensor exp_avg, exp_avg_sq;
    int64_t step = -1;
  };
  PieceState piece_state(const Piece& piece) const;

  std::vector<torch::Tensor> params_;
  std::vector<std::string> names_;
  ParameterShare share_;
  std::vector<Piece> pieces_;  // every rank's, in flat order
  torch::optim::AdamW adamw_;  // over the views of this rank's pieces
};

}  // namespace sgdrive
