#include "train/sharded_adamw.h"

#include <c10/util/string_utils.h>

#include <algorithm>
#include <map>

#include "common/error.h"

namespace sgdrive {
namespace {

// libtorch keys an optimizer's per-parameter state by the tensor's TensorImpl address
// (torch/csrc/api/src/optim/adamw.cpp).
std::string state_key(const torch::Tensor& t) { return c10::guts::to_string(t.unsafeGetTensorImpl()); }

std::vector<std::string> parameter_names(const torch::nn::Module& model, const std::vector<torch::Tensor>& params) {
  std::map<const void*, std::string> by_impl;
  for (const auto& p : model.named_parameters()) by_impl[p.value().unsafeGetTensorImpl()] = p.key();
  std::vector<std::string> names;
  for (const torch::Tensor& p : params) {
    auto it = by_impl.find(p.unsafeGetTensorImpl());
    require(it != by_impl.end(), "optimizer: a trainable tensor is not a parameter of the model");
    names.push_back(it->second);
  }
  return names;
}

// Start of rank r's share of `total` flat elements: an equal cut, rounded down to the alignment.
int64_t share_begin(int64_t total, int r, int ranks) {
  if (r >= ranks) return total;
  return std::min(total, total * r / ranks / kShareAlignment * kShareAlignment);
}

}  // namespace

ShardedAdamW::ShardedAdamW(const TrainConfig& c, const torch::nn::Module& model,
                           const std::vector<torch::Tensor>& params, ParameterShare share)
    : params_(params),
      names_(parameter_names(model, params)),
      share_(share),
      adamw_(std::vector<torch::Tensor>{}, torch::optim::AdamWOptions(c.lr)
                                               .betas({c.beta1, c.beta2})
                                               .eps(c.eps)
                                               .weight_decay(c.weight_decay)) {
  require(share.ranks >= 1 && share.rank >= 0 && share.rank < share.ranks, "optimizer: share {} of {} does not exist",
          share.rank, share.ranks);
  int64_t total = 0;
  for (const torch::Tensor& p : params_) total += p.numel();
  int64_t at = 0;  // flat position of the current parameter's first element
  int owner = 0;
  for (size_t i = 0; i < params_.size(); ++i) {
    const torch::Tensor& p = params_[i];
    require(p.is_contiguous(), "optimizer: parameter '{}' is not contiguous", names_[i]);
    const torch::Tensor flat = p.detach().view({-1});
    for (int64_t offset = 0; offset < p.numel();) {
      while (share_begin(total, owner + 1, share.ranks) <= at + offset) ++owner;
      const int64_t length = std::min(p.numel(), share_begin(total, owner + 1, share.ranks) - at) - offset;
      pieces_.push_back({i, offset, length, owner, flat.narrow(0, offset, length)});
      offset += length;
    }
    at += p.numel();
  }
  std::vector<torch::Tensor> views;
  for (const Piece* piece : owned_pieces()) views.push_back(piece->view);
  adamw_.param_groups()[0].params() = views;
}

std::vector<const ShardedAdamW::Piece*> ShardedAdamW::owned_pieces() const {
  std::vector<const Piece*> owned;
  for (const Piece& piece : pieces_)
    if (piece.owner == share_.rank) owned.push_back(&piece);
  return owned;
}

void ShardedAdamW::set_lr(double lr) { adamw_.param_groups()[0].options().set_lr(lr); }

void ShardedAdamW::zero_grad() {
  for (torch::Tensor& p : params_)
    if (p.mutable_grad().defined()) {
      p.mutable_grad().detach_();
      p.mutable_grad().zero_();
    }
}

void ShardedAdamW::step() {
  for (const Piece* piece : owned_pieces()) {
    const torch::Tensor& grad = params_[piece->param].grad();
    torch::Tensor view = piece->view;
    view.mutable_grad() = grad.defined() ? grad.detach().view({-1}).narrow(0, piece->offset, piece->length)
                                         : torch::Tensor();
  }
  adamw_.step();
}

ProcessGroup::Traffic ShardedAdamW::share_updates(ProcessGroup& group) {
  ProcessGroup::Traffic traffic;
  if (share_.ranks == 1) return traffic;
  require(share_.ranks == group.size() && share_.rank == group.rank(),
          "optimizer: share {} of {} used in rank {} of a {}-rank job", share_.rank, share_.ranks, group.rank(),
          group.size());
  for (int owner = 0; owner < share_.ranks; ++owner) {
    std::vector<torch::Tensor> views;
    for (const Piece& piece : pieces_)
      if (piece.owner == owner) views.push_back(piece.view);
    const ProcessGroup::Traffic t = group.broadcast(views, owner);
    traffic.seconds += t.seconds;
    traffic.bytes += t.bytes;
  }
  return traffic;
}

int64_t ShardedAdamW::share_elements() const {
  int64_t n = 0;
  for (const Piece* piece : owned_pieces()) n += piece->length;
  return n;
}

ShardedAdamW::PieceState ShardedAdamW::piece_state(const Piece& piece) const {
  auto it = adamw_.state().find(state_key(piece.view));
  if (it == adamw_.state().end()) return {};
  const auto& s = static_cast<const torch::optim::AdamWParamState&>(*it->second);
  require(!s.max_exp_avg_sq().defined(), "optimizer: amsgrad state is not supported");
  return {s.exp_avg(), s.exp_avg_sq(), s.step()};
}

OptimizerState ShardedAdamW::gather_state(ProcessGroup& group) const {
  require(share_.ranks == 1 || (share_.ranks == group.size() && share_.rank == group.rank()),
          "optimizer: share {} of {} used in rank {} of a {}-rank job", share_.rank, share_.ranks, group.rank(),
          group.size());
  OptimizerState out;
  if (share_.ranks == 1 && !group.main()) return out;
  // Every parameter's update count, from the rank that owns its first piece (-1: never updated).
  std::vector<int64_t> steps(params_.size(), -1);
  for (const Piece* piece : owned_pieces())
    if (piece->offset == 0) steps[piece->param] = piece_state(*piece).step;
  if (share_.ranks > 1)
    for (const std::vector<int64_t>& theirs : group.all_gather(steps))
      for (size_t i = 0; i < steps.size(); ++i) steps[i] = std::max(steps[i], theirs[i]);
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < params_.size(); ++i) {
    if (steps[i] < 0) continue;
    const torch::Tensor& p = params_[i];
    torch::Tensor exp_avg, exp_avg_sq;  // whole, flat, on rank 0
    if (group.main()) {
      exp_avg = torch::empty({p.numel()}, p.options());
      exp_avg_sq = torch::empty({p.numel()}, p.options());
    }
    for (const Piece& piece : pieces_) {
      if (piece.param != i) continue;
      std::vector<torch::Tensor> parts;
      if (piece.owner == share_.rank) {
        const PieceState s = piece_state(piece);
        require(s.step == steps[i], "optimizer: the pieces of '{}' were updated a different number of times",
                names_[i]);
        parts = {s.exp_avg, s.exp_avg_sq};
      } else if (group.main()) {
        parts = {exp_avg.narrow(0, piece.offset, piece.length), exp_avg_sq.narrow(0, piece.offset, piece.length)};
      } else {
        parts = {torch::empty({piece.length}, p.options()), torch::empty({piece.length}, p.options())};
      }
      if (share_.ranks > 1) group.broadcast(parts, piece.owner);
      if (group.main() && piece.owner == share_.rank) {
        exp_avg.narrow(0, piece.offset, piece.length).copy_(parts[0]);
        exp_avg_sq.narrow(0, piece.offset, piece.length).copy_(parts[1]);
      }
    }
    if (!group.main()) continue;
    const std::string name = "optimizer." + names_[i];
    out.tensors[name + ".exp_avg"] = exp_avg.view(p.sizes());
    out.tensors[name + ".exp_avg_sq"] = exp_avg_sq.view(p.sizes());
    out.metadata[name + ".step"] = std::to_string(steps[i]);
  }
  return out;
}

void ShardedAdamW::load_state(const vlm::SafetensorsFile& file) {
  const std::string& path = file.path();
  size_t restored = 0;
  for (size_t i = 0; i < params_.size(); ++i) {
    const std::string name = "optimizer." + names_[i];
    auto step = file.metadata().find(name + ".step");
    if (step == file.metadata().end()) continue;  // not updated before the checkpoint
    ++restored;
    int64_t count = 0;
    size_t used = 0;
    try {
      count = std::stoll(step->second, &used);
    } catch (const std::exception&) {
    }
    require(used > 0 && used == step->second.size() && count >= 1,
            "{}: metadata '{}.step' = '{}' is not a positive integer", path, name, step->second);
    std::vector<const Piece*> mine;
    for (const Piece* piece : owned_pieces())
      if (piece->param == i) mine.push_back(piece);
    if (mine.empty()) continue;
    auto moment = [&](const std::string& suffix) {
      const torch::Tensor t = file.read(name + suffix, torch::kFloat32);
      require(t.sizes() == params_[i].sizes(), "{}: tensor '{}{}' has the wrong shape", path, name, suffix);
      return t.view({-1});
    };
    const torch::Tensor exp_avg = moment(".exp_avg"), exp_avg_sq = moment(".exp_avg_sq");
    for (const Piece* piece : mine) {
      auto state = std::make_unique<torch::optim::AdamWParamState>();
      state->step(count);
      state->exp_avg(exp_avg.narrow(0, piece->offset, piece->length).clone());
      state->exp_avg_sq(exp_avg_sq.narrow(0, piece->offset, piece->length).clone());
      adamw_.state()[state_key(piece->view)] = std::move(state);
    }
  }
  require(restored * 2 == file.entries().size(), "{}: holds state of parameters the model does not optimise", path);
}

}  // namespace sgdrive
