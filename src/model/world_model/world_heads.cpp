#include "model/world_model/world_heads.h"

#include "common/error.h"

namespace sgdrive::world_model {

WorldHeadsImpl::WorldHeadsImpl(const WorldModelConfig& c) : config_(c) {
  const int64_t d = c.hidden;
  const QueryCounts& q = c.queries;
  const double std = c.linear_init_std;
  if (q.occ > 0) occ = register_module("occ", OccupancyDecoder(d, c.occupancy, std));
  if (q.agent > 0) agent = register_module("agent", AgentHead(d, c.agent, std));
  if (q.goal > 0) goal = register_module("goal", GoalHead(d, c.goal, std));
  if (q.dream_world && q.occ > 0) occ_future = register_module("occ_future", OccupancyDecoder(d, c.occupancy, std));
  if (q.dream_world && q.agent > 0) agent_future = register_module("agent_future", AgentHead(d, c.agent, std));
}

WorldPredictions WorldHeadsImpl::forward(const QueryStates& s) {
  WorldPredictions p;
  if (occ) p.occ = occ->forward(s[QueryGroup::kOcc]);
  if (agent) p.agent = agent->forward(s[QueryGroup::kAgent], s.agent_references);
  if (goal) p.goal = goal->forward(s[QueryGroup::kGoal]);
  if (occ_future) p.occ_future = occ_future->forward(s[QueryGroup::kOccFuture]);
  if (agent_future && s.ego_displacement.defined()) {
    // future_selection: future query i tracks current query i. It starts where that agent lies in
    // the future ego frame if it stands still, with its class logits; the head learns the changes
    // (the agent's own motion, an agent leaving or entering the view).
    const torch::Tensor moved =
        p.agent.boxes.narrow(2, 0, 2).detach() - s.ego_displacement.unsqueeze(1).to(p.agent.boxes.scalar_type());
    p.agent_future = agent_future->forward(s[QueryGroup::kAgentFuture], moved);
    p.agent_future.logits = p.agent_future.logits + p.agent.logits.detach();
  } else if (agent_future) {
    p.agent_future = agent_future->forward(s[QueryGroup::kAgentFuture]);
  }
  return p;
}

WorldLoss WorldHeadsImpl::loss(const WorldPredictions& p, const WorldTargets& t, torch::Generator& generator,
                               const LossShare& share) const {
  const LossWeights& w = config_.loss_weights;
  WorldLoss loss;
  std::vector<torch::Tensor> terms;
  if (occ) {
    loss.occ = occupancy_loss(p.occ, t.occ, config_.occupancy_loss, generator, share);
    terms.push_back(w.occ * loss.occ.total);
  }
  if (occ_future) {
    loss.occ_future = occupancy_loss(p.occ_future, t.occ_future, config_.occupancy_loss, generator, share);
    terms.push_back(w.occ * loss.occ_future.total);
  }
  if (agent) {
    loss.agent = agent_loss(p.agent, t.agent, config_.agent_loss, share);
    terms.push_back(w.agent * loss.agent.total);
  }
  if (agent_future) {
    loss.agent_future = agent_loss(p.agent_future, t.agent_future, config_.agent_loss, share);
    terms.push_back(w.agent_future * loss.agent_future.total);
  }
  if (goal) {
    loss.goal = goal_loss(p.goal, t.goal);
    terms.push_back(w.goal * loss.goal);
  }
  require(!terms.empty(), "world loss: every query group is disabled");
  loss.total = terms[0];
  for (size_t i = 1; i < terms.size(); ++i) loss.total = loss.total + terms[i];
  return loss;
}

}  // namespace sgdrive::world_model
