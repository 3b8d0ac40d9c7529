#include "learned_agents/ego_mlp_agent.h"

#include "model/ego_mlp.h"
#include "train/checkpoint.h"
#include "train/ego_mlp_run.h"
#include "train/ego_mlp_train.h"

namespace sgdrive {

namespace {

class EgoMlpAgent : public Agent {
 public:
  explicit EgoMlpAgent(const std::string& run_dir) {
    const std::string dir = latest_checkpoint(run_dir);
    const EgoMlpRunConfig config = parse_ego_mlp_run_config(checkpoint_config(dir), dir + "/config.json");
    model_ = std::make_shared<EgoMlpImpl>(config.model);
    load_model_weights(dir, *model_);
    model_->eval();
  }

  std::string name() const override { return "ego_mlp"; }

  // Forward passes only read the weights, so concurrent plans are safe.
  Trajectory plan(const AgentInput& input) const override {
    torch::NoGradGuard no_grad;
    const std::array<float, 8> f = ego_status_features(input);
    const torch::Tensor x = torch::from_blob(const_cast<float*>(f.data()), {1, kEgoStatusFeatures}).clone();
    const torch::Tensor poses = model_->forward(x)[0].to(torch::kDouble).contiguous();
    const double* p = poses.data_ptr<double>();
    Trajectory t;
    for (int64_t k = 0; k < poses.size(0); ++k) t.poses.emplace_back(p[3 * k], p[3 * k + 1], p[3 * k + 2]);
    return t;
  }

 private:
  std::shared_ptr<EgoMlpImpl> model_;
};

}  // namespace

std::unique_ptr<Agent> load_ego_mlp_agent(const std::string& run_dir) { return std::make_unique<EgoMlpAgent>(run_dir); }

}  // namespace sgdrive
