#include "model/world_model/agent_head.h"

#include <cmath>

#include "common/assignment.h"
#include "common/error.h"
#include "model/world_model/world_queries.h"

namespace sgdrive::world_model {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

constexpr int64_t kBoxDims = 7;
constexpr int64_t kAgentClasses = kAgentNoObject + 1;  // vehicle, pedestrian, bicycle, no object

// Linear layers in → hidden… → out with ReLU between them.
static nn::Sequential relu_mlp(int64_t in, const std::vector<int>& hidden, int64_t out) {
  nn::Sequential mlp;
  for (int width : hidden) {
    mlp->push_back(nn::Linear(in, width));
    mlp->push_back(nn::ReLU());
    in = width;
  }
  mlp->push_back(nn::Linear(in, out));
  return mlp;
}

AgentHeadImpl::AgentHeadImpl(int64_t d, const AgentHeadConfig& c, double linear_init_std) : config_(c) {
  state_mlp = register_module("state_mlp", relu_mlp(d, c.state_hidden, kBoxDims));
  class_mlp = register_module("class_mlp", relu_mlp(d, c.class_hidden, kAgentClasses));
  init_world_weights(*this, linear_init_std);
}

torch::Tensor AgentHeadImpl::centre(const torch::Tensor& raw, const torch::Tensor& references) const {
  const torch::Tensor u = torch::tanh(raw.narrow(2, 0, 2));
  if (references.defined()) return references + u * config_.reference_offset_m;
  return torch::stack({(u.select(2, 0) + 1) / 2 * config_.x_max, u.select(2, 1) * config_.y_max}, 2);
}

AgentPrediction AgentHeadImpl::forward(const torch::Tensor& tokens, const torch::Tensor& references) {
  const torch::Tensor raw = state_mlp->forward(tokens);
  require(!references.defined() || references.sizes() == raw.narrow(2, 0, 2).sizes(),
          "agent head: references must be [B, {}, 2]", raw.size(1));
  const torch::Tensor yaw = torch::tanh(raw.select(2, 6)) * M_PI;
  return {class_mlp->forward(tokens), torch::cat({centre(raw, references), raw.narrow(2, 2, 4), yaw.unsqueeze(2)}, 2)};
}

AgentTruth agent_truth(const std::vector<AgentTarget>& targets) {
  const int64_t n = static_cast<int64_t>(targets.size());
  AgentTruth truth{torch::empty({n}, torch::kLong), torch::empty({n, kBoxDims}, torch::kFloat32)};
  for (int64_t i = 0; i < n; ++i) {
    truth.labels[i] = targets[i].label;
    truth.boxes[i] = torch::tensor(std::vector<float>(targets[i].box.begin(), targets[i].box.end()));
  }
  return truth;
}

static void check_truth(const AgentTruth& t) {
  require(t.labels.dim() == 1 && t.boxes.dim() == 2 && t.boxes.size(0) == t.labels.size(0) &&
              t.boxes.size(1) == kBoxDims,
          "agent loss: ground truth must be labels [n] and boxes [n, 7]");
  require(t.labels.numel() == 0 || (t.labels.min().item<int64_t>() >= 0 && t.labels.max().item<int64_t>() < kAgentNoObject),
          "agent loss: ground-truth labels must be 0 (vehicle), 1 (pedestrian) or 2 (bicycle)");
}

std::vector<std::pair<int, int>> match_agents(const torch::Tensor& logits, const torch::Tensor& boxes,
                                              const AgentTruth& truth, const AgentLossConfig& c) {
  check_truth(truth);
  const int64_t queries = logits.size(0), n = truth.labels.size(0);
  if (n == 0) return {};
  torch::NoGradGuard no_grad;
  const torch::Tensor labels = truth.labels.to(torch::kCPU);
  // −log softmax over the real classes only (the no-object logit is excluded, §6.2), or over all four.
  const torch::Tensor all_logits = logits.detach().to(torch::kCPU, torch::kDouble);
  const torch::Tensor class_logits = c.match_no_object ? all_logits : all_logits.narrow(1, 0, kAgentNoObject);
  const torch::Tensor class_cost = -torch::log_softmax(class_logits, 1).index_select(1, labels);  // [Q, n]
  const torch::Tensor xy = boxes.detach().to(torch::kCPU, torch::kDouble).narrow(1, 0, 2);
  const torch::Tensor truth_xy = truth.boxes.to(torch::kCPU, torch::kDouble).narrow(1, 0, 2);
  const torch::Tensor xy_cost = torch::cdist(xy, truth_xy, 1.0);                    // L1 of the centres
  const torch::Tensor cost = (c.match_class_weight * class_cost + c.match_xy_weight * xy_cost).contiguous();
  const double* data = cost.data_ptr<double>();
  return linear_sum_assignment(std::vector<double>(data, data + queries * n), static_cast<int>(queries),
                               static_cast<int>(n));
}

AgentLoss agent_loss(const AgentPrediction& p, const std::vector<AgentTruth>& truths, const AgentLossConfig& c,
                     const LossShare& share) {
  const int64_t B = p.logits.size(0), Q = p.logits.size(1);
  require(static_cast<int64_t>(truths.size()) == B, "agent loss: {} ground-truth sets for a batch of {}", truths.size(), B);
  const torch::Device device = p.logits.device();
  torch::Tensor classes = torch::full({B, Q}, kAgentNoObject, torch::kLong);
  std::vector<torch::Tensor> matched_pred, matched_truth;
  int64_t total_truths = 0;
  for (int64_t b = 0; b < B; ++b) {
    const auto pairs = match_agents(p.logits[b], p.boxes[b], truths[b], c);
    total_truths += truths[b].labels.size(0);
    if (pairs.empty()) continue;
    std::vector<int64_t> rows, cols;
    for (auto [q, g] : pairs) {
      rows.push_back(q);
      cols.push_back(g);
    }
    const torch::Tensor row_index = torch::tensor(rows), col_index = torch::tensor(cols);
    classes[b].index_put_({row_index}, truths[b].labels.to(torch::kCPU).index_select(0, col_index));
    matched_pred.push_back(p.boxes[b].index_select(0, row_index.to(device)));
    matched_truth.push_back(truths[b].boxes.to(device, p.boxes.scalar_type()).index_select(0, col_index.to(device)));
  }
  AgentLoss loss;
  const torch::Tensor class_weights = torch::tensor({1.0, 1.0, 1.0, c.no_object_weight}, p.logits.options());
  loss.ce = shared_cross_entropy(p.logits.reshape({B * Q, kAgentClasses}), classes.view({-1}).to(device), class_weights,
                                 share);
  const double normaliser = std::max(share.whole(double(total_truths)), 1.0);
  loss.l1 = matched_pred.empty()
                ? torch::zeros({}, p.boxes.options())
                : share.divide((torch::cat(matched_pred) - torch::cat(matched_truth)).abs().sum(), normaliser);
  loss.total = loss.ce + loss.l1;
  return loss;
}

}  // namespace sgdrive::world_model
