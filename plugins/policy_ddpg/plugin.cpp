// hilorl_policy_ddpg.so: the policy.ddpg component (DDPG / TD3 option policy).
#include "ddpg.hpp"
#include "hilorl/cpp/adapters.hpp"

namespace {

using namespace hilorl;

class DdpgPolicy : public sdk::Policy {
 public:
  DdpgPolicy(const sdk::Config& cfg, sdk::Host) : engine_(ddpg::Config::from(cfg)) {}
  void bind(const sdk::Box& o, const sdk::Box& a, uint64_t seed) override { engine_.bind(o, a, seed); }
  void act(uint32_t batch, const double* obs, bool explore, double* action) override {
    engine_.act(batch, obs, explore, action);
  }
  void observe(const double* o, const double* a, double r, const double* o2, bool term) override {
    engine_.observe(o, a, r, o2, term);
  }
  void episode_start() override { engine_.episode_start(); }
  hlr_policy_stats update(uint32_t n) override { return engine_.update(n); }
  std::vector<uint8_t> save(uint32_t flags) const override { return engine_.save(flags); }
  void load(const uint8_t* data, uint64_t size) override { engine_.load(data, size); }

 private:
  ddpg::Ddpg engine_;
};

const hlr_component kComponents[] = {sdk::policy_component<DdpgPolicy>(
    "policy.ddpg",
    "DDPG with TD3 switches (twin critics, target smoothing, delayed actor), Gaussian or OU noise, "
    "observation normalisation, replay ring buffer.",
    ddpg::kDefaultsJson)};

}  // namespace

HLR_SDK_PLUGIN("hilorl-policy-ddpg", "0.1.0", kComponents)
