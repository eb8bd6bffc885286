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

const char* const kDocs = R"json({
    "actor_hidden": "hidden widths of the actor (ReLU)",
    "critic_hidden": "hidden widths of each critic (ReLU)",
    "actor_lr": "Adam learning rate of the actor",
    "critic_lr": "Adam learning rate of the critics",
    "gamma": "discount (paper: 0.99 highway, 0.95 Fetch)",
    "tau": "Polyak factor: target = (1 - tau) target + tau online",
    "batch_size": "transitions per update",
    "buffer_size": "replay ring capacity (allocated at bind: 4 bytes x (2 obs + act + 2) each)",
    "warmup_steps": "transitions observed before the first update",
    "random_warmup": "explore with uniform random actions during the warm-up",
    "twin_critics": "TD3: two critics, the target takes their minimum",
    "policy_delay": "TD3: actor and target updates every this many critic updates (1 = DDPG)",
    "target_smoothing": "TD3: noise on the target action",
    "target_noise": "std of the target-action noise, in half-ranges of the action box",
    "target_noise_clip": "that noise is clipped to +- this",
    "noise": "exploration noise: \"gaussian\", \"ou\" (Ornstein-Uhlenbeck) or \"none\"",
    "noise_std": "Gaussian std, or OU sigma, in half-ranges of the action box",
    "ou_theta": "OU mean reversion",
    "ou_dt": "OU time step",
    "normalize_obs": "running mean / std normalisation of observations (actor and critics)",
    "obs_clip": "normalised observations are clipped to +- this",
    "reward_scale": "rewards are multiplied by this in the TD target",
    "weight_decay": "decoupled (AdamW) weight decay for all networks",
    "max_grad_norm": "> 0: clip each network's gradient to this global L2 norm",
    "seed": ">= 0 overrides the seed given to bind"
})json";

const hilorl::sdk::Component kComponents[] = {sdk::policy_component<DdpgPolicy>(
    "policy.ddpg",
    "DDPG with TD3 switches (twin critics, target smoothing, delayed actor), Gaussian or OU noise, "
    "observation normalisation, replay ring buffer.",
    ddpg::kDefaultsJson, kDocs)};

}  // namespace

HLR_SDK_PLUGIN("hilorl-policy-ddpg", "0.1.0", kComponents)
