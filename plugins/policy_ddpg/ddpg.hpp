// DDPG with TD3's switches (twin critics, target policy smoothing, delayed actor updates) as
// one self-contained learner: the engine behind the policy.ddpg component. Networks run in
// float; actions are tanh-bounded in [-1, 1] inside the learner and scaled to the action box
// at the boundary. Every key of the config is documented in README.md.
#ifndef HILORL_POLICY_DDPG_DDPG_HPP
#define HILORL_POLICY_DDPG_DDPG_HPP

#include <cstdint>
#include <string>
#include <vector>

#include "hilorl/cpp/config.hpp"
#include "hilorl/cpp/interfaces.hpp"
#include "hilorl/cpp/serial.hpp"
#include "hilorl/nn/nn.hpp"

namespace hilorl::ddpg {

// Every key with its default: the component's default_config_json.
extern const char* const kDefaultsJson;

enum class Noise : uint32_t { none = 0, gaussian = 1, ou = 2 };

struct Config {
  std::vector<int> actor_hidden{256, 256}, critic_hidden{256, 256};
  double actor_lr = 1e-3, critic_lr = 1e-3;
  double gamma = 0.99, tau = 0.005;
  uint32_t batch_size = 256;
  uint64_t buffer_size = 200000;
  uint64_t warmup_steps = 1000;
  bool random_warmup = true;
  bool twin_critics = true;
  uint32_t policy_delay = 2;
  bool target_smoothing = true;
  double target_noise = 0.2, target_noise_clip = 0.5;
  Noise noise = Noise::gaussian;
  double noise_std = 0.1, ou_theta = 0.15, ou_dt = 0.01;
  bool normalize_obs = true;
  double obs_clip = 5.0;
  double reward_scale = 1.0;
  double weight_decay = 0.0, max_grad_norm = 0.0;
  int64_t seed = -1;
  // Parse and validate a resolved sdk::Config (errors name the key).
  static Config from(const sdk::Config& cfg);
};

class Ddpg {
 public:
  explicit Ddpg(Config cfg);

  void bind(const sdk::Box& observation, const sdk::Box& action, uint64_t seed);
  // obs: batch x obs_dim, action: batch x act_dim (row-major, in the action box's units).
  void act(uint32_t batch, const double* obs, bool explore, double* action);
  void observe(const double* obs, const double* action, double reward, const double* next_obs, bool terminated);
  void episode_start();
  hlr_policy_stats update(uint32_t n);
  std::vector<uint8_t> save(uint32_t flags) const;
  void load(const uint8_t* data, uint64_t size);

  // For tests and benchmarks.
  const Config& config() const { return cfg_; }
  uint64_t replay_size() const { return replay_.size; }
  uint64_t total_steps() const { return learner_.steps; }
  int obs_dim() const { return obs_dim_; }
  int act_dim() const { return act_dim_; }

 private:
  // Everything learned or random that a checkpoint restores (the replay buffer aside).
  struct Learner {
    nn::Mlp<float> actor, actor_targ, q1, q1_targ, q2, q2_targ;
    nn::Adam<float> actor_opt, q1_opt, q2_opt;
    nn::RunningNorm norm;
    nn::Rng rng;
    std::vector<double> ou;  // Ornstein-Uhlenbeck state per (row, action dim)
    uint64_t steps = 0, updates = 0, actor_updates = 0;
  };
  // A pre-allocated ring of transitions; actions stored in the learner's [-1, 1] units.
  struct Replay {
    uint64_t capacity = 0, size = 0, head = 0;
    std::vector<float> obs, act, rew, next_obs, done;
    void allocate(uint64_t cap, int od, int ad);
  };

  void require_bound(const char* what) const;
  void train_step(hlr_policy_stats& acc, uint32_t& actor_steps);
  void write_state(sdk::Writer& w, uint32_t flags) const;

  Config cfg_;
  bool bound_ = false;
  int obs_dim_ = 0, act_dim_ = 0;
  std::vector<double> act_low_, act_high_;
  Learner learner_;
  Replay replay_;
  // Pre-sized workspaces (batch_size for updates; grown for larger act batches).
  std::vector<float> b_obs_, b_next_, b_act_, b_rew_, b_done_, b_qin_, b_qin2_, b_y_, b_dq_, b_dqin_,
      b_dpi_, b_tq_, act_in_;
};

}  // namespace hilorl::ddpg

#endif
