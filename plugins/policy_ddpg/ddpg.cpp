// DDPG / TD3 learner, top to bottom: config, binding, acting with exploration noise, the replay
// ring, one update (target, twin critics, delayed actor, Polyak), and the checksummed state blob.
#include "ddpg.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace hilorl::ddpg {

using sdk::Error;
using sdk::require;

const char* const kDefaultsJson = R"({
  "actor_hidden": [256, 256],
  "critic_hidden": [256, 256],
  "actor_lr": 0.001,
  "critic_lr": 0.001,
  "gamma": 0.99,
  "tau": 0.005,
  "batch_size": 256,
  "buffer_size": 200000,
  "warmup_steps": 1000,
  "random_warmup": true,
  "twin_critics": true,
  "policy_delay": 2,
  "target_smoothing": true,
  "target_noise": 0.2,
  "target_noise_clip": 0.5,
  "noise": "gaussian",
  "noise_std": 0.1,
  "ou_theta": 0.15,
  "ou_dt": 0.01,
  "normalize_obs": true,
  "obs_clip": 5.0,
  "reward_scale": 1.0,
  "weight_decay": 0.0,
  "max_grad_norm": 0.0,
  "seed": -1
})";

namespace {

constexpr uint32_t kMagic = 0x47504448;  // "HDPG"
constexpr uint32_t kVersion = 1;
constexpr const char* kId = "policy.ddpg";

std::string key(const std::string& k) { return std::string(kId) + "." + k; }

std::vector<int> widths(const sdk::Config& cfg, const std::string& k) {
  std::vector<int> w = cfg.get<std::vector<int>>(k);
  require(!w.empty(), HLR_ERR_INVALID_ARGUMENT, key(k) + ": needs at least one hidden layer");
  for (size_t i = 0; i < w.size(); ++i)
    require(w[i] > 0 && w[i] <= 65536, HLR_ERR_INVALID_ARGUMENT,
            key(k) + "[" + std::to_string(i) + "] = " + std::to_string(w[i]) + " must be in [1, 65536]");
  return w;
}

void in_range(double v, double lo, double hi, const std::string& k) {
  require(std::isfinite(v) && v >= lo && v <= hi, HLR_ERR_INVALID_ARGUMENT,
          key(k) + " = " + std::to_string(v) + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

template <class T>
void append(std::vector<uint8_t>& out, const T* p, size_t n) {
  const auto* b = reinterpret_cast<const uint8_t*>(p);
  out.insert(out.end(), b, b + n * sizeof(T));
}

}  // namespace

Config Config::from(const sdk::Config& c) {
  Config k;
  k.actor_hidden = widths(c, "actor_hidden");
  k.critic_hidden = widths(c, "critic_hidden");
  k.actor_lr = c.get<double>("actor_lr");
  k.critic_lr = c.get<double>("critic_lr");
  in_range(k.actor_lr, 0, 1, "actor_lr");
  in_range(k.critic_lr, 0, 1, "critic_lr");
  k.gamma = c.get<double>("gamma");
  in_range(k.gamma, 0, 1, "gamma");
  k.tau = c.get<double>("tau");
  in_range(k.tau, 0, 1, "tau");
  k.batch_size = c.get<uint32_t>("batch_size");
  require(k.batch_size >= 1 && k.batch_size <= 65536, HLR_ERR_INVALID_ARGUMENT, key("batch_size") + " must be in [1, 65536]");
  k.buffer_size = c.get<uint64_t>("buffer_size");
  require(k.buffer_size >= k.batch_size && k.buffer_size <= (1ull << 32), HLR_ERR_INVALID_ARGUMENT,
          key("buffer_size") + " must be >= batch_size and <= 2^32");
  k.warmup_steps = c.get<uint64_t>("warmup_steps");
  k.random_warmup = c.get<bool>("random_warmup");
  k.twin_critics = c.get<bool>("twin_critics");
  k.policy_delay = c.get<uint32_t>("policy_delay");
  require(k.policy_delay >= 1, HLR_ERR_INVALID_ARGUMENT, key("policy_delay") + " must be >= 1");
  k.target_smoothing = c.get<bool>("target_smoothing");
  k.target_noise = c.get<double>("target_noise");
  in_range(k.target_noise, 0, 10, "target_noise");
  k.target_noise_clip = c.get<double>("target_noise_clip");
  in_range(k.target_noise_clip, 0, 10, "target_noise_clip");
  k.noise = c.choice<Noise>("noise", {{"gaussian", Noise::gaussian}, {"ou", Noise::ou}, {"none", Noise::none}});
  k.noise_std = c.get<double>("noise_std");
  in_range(k.noise_std, 0, 10, "noise_std");
  k.ou_theta = c.get<double>("ou_theta");
  in_range(k.ou_theta, 0, 1e3, "ou_theta");
  k.ou_dt = c.get<double>("ou_dt");
  in_range(k.ou_dt, 1e-9, 1e3, "ou_dt");
  k.normalize_obs = c.get<bool>("normalize_obs");
  k.obs_clip = c.get<double>("obs_clip");
  in_range(k.obs_clip, 1e-6, 1e9, "obs_clip");
  k.reward_scale = c.get<double>("reward_scale");
  in_range(k.reward_scale, -1e9, 1e9, "reward_scale");
  k.weight_decay = c.get<double>("weight_decay");
  in_range(k.weight_decay, 0, 1e3, "weight_decay");
  k.max_grad_norm = c.get<double>("max_grad_norm");
  in_range(k.max_grad_norm, 0, 1e12, "max_grad_norm");
  k.seed = c.get<int64_t>("seed");
  return k;
}

void Ddpg::Replay::allocate(uint64_t cap, int od, int ad) {
  capacity = cap, size = 0, head = 0;
  obs.assign(cap * od, 0.0f);
  next_obs.assign(cap * od, 0.0f);
  act.assign(cap * ad, 0.0f);
  rew.assign(cap, 0.0f);
  done.assign(cap, 0.0f);
}

Ddpg::Ddpg(Config cfg) : cfg_(std::move(cfg)) {}

void Ddpg::require_bound(const char* what) const {
  if (!bound_) throw Error(HLR_ERR_STATE, std::string(what) + " called before bind");
}

void Ddpg::bind(const sdk::Box& observation, const sdk::Box& action, uint64_t seed) {
  require(!bound_, HLR_ERR_STATE, "bind called twice");
  require(observation.dim() > 0 && action.dim() > 0, HLR_ERR_INVALID_ARGUMENT,
          "observation and action spaces must not be empty");
  for (uint32_t i = 0; i < action.dim(); ++i)
    require(std::isfinite(action.low[i]) && std::isfinite(action.high[i]) && action.low[i] < action.high[i],
            HLR_ERR_INVALID_ARGUMENT,
            "action[" + std::to_string(i) + "] (" + action.names[i] +
                ") needs finite bounds with low < high: tanh actions are scaled to the box");
  obs_dim_ = static_cast<int>(observation.dim());
  act_dim_ = static_cast<int>(action.dim());
  act_low_ = action.low;
  act_high_ = action.high;

  Learner& L = learner_;
  L.rng.seed_with(cfg_.seed >= 0 ? static_cast<uint64_t>(cfg_.seed) : seed);
  std::vector<int> as = {obs_dim_}, qs = {obs_dim_ + act_dim_};
  as.insert(as.end(), cfg_.actor_hidden.begin(), cfg_.actor_hidden.end());
  qs.insert(qs.end(), cfg_.critic_hidden.begin(), cfg_.critic_hidden.end());
  as.push_back(act_dim_);
  qs.push_back(1);
  L.actor = nn::Mlp<float>(as, nn::Activation::relu, nn::Activation::tanh);
  L.q1 = nn::Mlp<float>(qs, nn::Activation::relu, nn::Activation::identity);
  L.actor.init(L.rng);
  L.q1.init(L.rng);
  if (cfg_.twin_critics) {
    L.q2 = nn::Mlp<float>(qs, nn::Activation::relu, nn::Activation::identity);
    L.q2.init(L.rng);
  }
  L.actor_targ = L.actor;
  L.q1_targ = L.q1;
  L.q2_targ = L.q2;
  nn::AdamConfig ac{.lr = cfg_.actor_lr, .weight_decay = cfg_.weight_decay, .max_grad_norm = cfg_.max_grad_norm};
  nn::AdamConfig qc = ac;
  qc.lr = cfg_.critic_lr;
  L.actor_opt = nn::Adam<float>(L.actor.size(), ac);
  L.q1_opt = nn::Adam<float>(L.q1.size(), qc);
  L.q2_opt = nn::Adam<float>(L.q2.size(), qc);
  L.norm = nn::RunningNorm(obs_dim_, cfg_.obs_clip);
  L.ou.assign(act_dim_, 0.0);
  L.steps = L.updates = L.actor_updates = 0;

  replay_.allocate(cfg_.buffer_size, obs_dim_, act_dim_);
  const size_t B = cfg_.batch_size, od = obs_dim_, ad = act_dim_;
  b_obs_.assign(B * od, 0), b_next_.assign(B * od, 0), b_act_.assign(B * ad, 0);
  b_rew_.assign(B, 0), b_done_.assign(B, 0), b_y_.assign(B, 0), b_dq_.assign(B, 0), b_tq_.assign(B, 0);
  b_qin_.assign(B * (od + ad), 0), b_qin2_.assign(B * (od + ad), 0), b_dqin_.assign(B * (od + ad), 0);
  b_dpi_.assign(B * ad, 0);
  act_in_.assign(od, 0);
  for (auto* net : {&L.actor, &L.actor_targ, &L.q1, &L.q1_targ, &L.q2, &L.q2_targ})
    if (net->layers() > 0) net->reserve(static_cast<int>(B));
  bound_ = true;
}

void Ddpg::act(uint32_t batch, const double* obs, bool explore, double* action) {
  require_bound("act");
  if (batch == 0) throw Error(HLR_ERR_INVALID_ARGUMENT, "act: batch must be > 0");
  const size_t od = obs_dim_, ad = act_dim_;
  // (Messages are built only on failure: act and observe must not allocate.)
  for (size_t k = 0; k < batch * od; ++k)
    if (!std::isfinite(obs[k]))
      throw Error(HLR_ERR_NUMERIC, "act: obs[" + std::to_string(k / od) + "][" + std::to_string(k % od) + "] is not finite");
  Learner& L = learner_;
  if (act_in_.size() < batch * od) act_in_.resize(batch * od);  // grows once per larger batch
  if (cfg_.normalize_obs)
    L.norm.normalize(obs, static_cast<int>(batch), act_in_.data());
  else
    for (size_t k = 0; k < batch * od; ++k) act_in_[k] = static_cast<float>(obs[k]);
  const float* y = L.actor.forward(act_in_.data(), static_cast<int>(batch));
  const bool random = explore && cfg_.random_warmup && L.steps < cfg_.warmup_steps;
  if (explore && cfg_.noise == Noise::ou && L.ou.size() < batch * ad) L.ou.resize(batch * ad, 0.0);
  const double ou_scale = cfg_.noise_std * std::sqrt(cfg_.ou_dt);
  for (size_t j = 0; j < batch; ++j)
    for (size_t i = 0; i < ad; ++i) {
      double a = y[j * ad + i];
      if (random) {
        a = L.rng.uniform(-1.0, 1.0);
      } else if (explore && cfg_.noise == Noise::gaussian) {
        a += cfg_.noise_std * L.rng.normal();
      } else if (explore && cfg_.noise == Noise::ou) {
        double& x = L.ou[j * ad + i];
        x += -cfg_.ou_theta * x * cfg_.ou_dt + ou_scale * L.rng.normal();
        a += x;
      }
      a = std::clamp(a, -1.0, 1.0);
      action[j * ad + i] = act_low_[i] + 0.5 * (a + 1.0) * (act_high_[i] - act_low_[i]);
    }
}

void Ddpg::observe(const double* obs, const double* action, double reward, const double* next_obs,
                   bool terminated) {
  require_bound("observe");
  const size_t od = obs_dim_, ad = act_dim_;
  for (size_t i = 0; i < od; ++i) {
    if (!std::isfinite(obs[i])) throw Error(HLR_ERR_NUMERIC, "observe: obs[" + std::to_string(i) + "] is not finite");
    if (!std::isfinite(next_obs[i]))
      throw Error(HLR_ERR_NUMERIC, "observe: next_obs[" + std::to_string(i) + "] is not finite");
  }
  for (size_t i = 0; i < ad; ++i)
    if (!std::isfinite(action[i])) throw Error(HLR_ERR_NUMERIC, "observe: action[" + std::to_string(i) + "] is not finite");
  if (!std::isfinite(reward)) throw Error(HLR_ERR_NUMERIC, "observe: reward is not finite");
  Replay& R = replay_;
  const uint64_t h = R.head;
  for (size_t i = 0; i < od; ++i) {
    R.obs[h * od + i] = static_cast<float>(obs[i]);
    R.next_obs[h * od + i] = static_cast<float>(next_obs[i]);
  }
  for (size_t i = 0; i < ad; ++i) {  // back to the learner's [-1, 1] units
    double a = 2.0 * (action[i] - act_low_[i]) / (act_high_[i] - act_low_[i]) - 1.0;
    R.act[h * ad + i] = static_cast<float>(std::clamp(a, -1.0, 1.0));
  }
  R.rew[h] = static_cast<float>(reward);
  R.done[h] = terminated ? 1.0f : 0.0f;
  R.head = (h + 1) % R.capacity;
  R.size = std::min(R.size + 1, R.capacity);
  if (cfg_.normalize_obs) learner_.norm.update(obs, 1);
  ++learner_.steps;
}

void Ddpg::episode_start() {
  require_bound("episode_start");
  std::fill(learner_.ou.begin(), learner_.ou.end(), 0.0);
}

hlr_policy_stats Ddpg::update(uint32_t n) {
  require_bound("update");
  hlr_policy_stats st{};
  st.struct_size = sizeof(hlr_policy_stats);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  st.critic_loss = st.actor_loss = st.q_mean = nan;
  if (replay_.size < cfg_.batch_size || learner_.steps < cfg_.warmup_steps || n == 0) {
    st.total_updates = learner_.updates;
    return st;
  }
  hlr_policy_stats acc{};
  uint32_t actor_steps = 0;
  for (uint32_t k = 0; k < n; ++k) train_step(acc, actor_steps);
  st.updates = n;
  st.total_updates = learner_.updates;
  st.critic_loss = acc.critic_loss / n;
  st.q_mean = acc.q_mean / n;
  if (actor_steps) st.actor_loss = acc.actor_loss / actor_steps;
  return st;
}

// One TD3 update on a sampled batch. Batches are sample-major (sample j at j * dim), which is
// each network's column-major dim x batch input.
void Ddpg::train_step(hlr_policy_stats& acc, uint32_t& actor_steps) {
  Learner& L = learner_;
  const int B = static_cast<int>(cfg_.batch_size);
  const size_t od = obs_dim_, ad = act_dim_, qd = od + ad;
  for (int j = 0; j < B; ++j) {
    const uint64_t k = L.rng.below(replay_.size);
    std::memcpy(&b_obs_[j * od], &replay_.obs[k * od], od * sizeof(float));
    std::memcpy(&b_next_[j * od], &replay_.next_obs[k * od], od * sizeof(float));
    std::memcpy(&b_act_[j * ad], &replay_.act[k * ad], ad * sizeof(float));
    b_rew_[j] = replay_.rew[k];
    b_done_[j] = replay_.done[k];
  }
  if (cfg_.normalize_obs) {
    L.norm.normalize(b_obs_.data(), B, b_obs_.data());
    L.norm.normalize(b_next_.data(), B, b_next_.data());
  }

  // Target: y = r + gamma (1 - done) min_i Q_i'(s', clip(pi'(s') + clip(noise)))
  const float* a2 = L.actor_targ.forward(b_next_.data(), B);
  const float nclip = static_cast<float>(cfg_.target_noise_clip);
  for (int j = 0; j < B; ++j) {
    std::memcpy(&b_qin2_[j * qd], &b_next_[j * od], od * sizeof(float));
    for (size_t i = 0; i < ad; ++i) {
      float a = a2[j * ad + i];
      if (cfg_.target_smoothing)
        a += std::clamp(static_cast<float>(cfg_.target_noise * L.rng.normal()), -nclip, nclip);
      b_qin2_[j * qd + od + i] = std::clamp(a, -1.0f, 1.0f);
    }
  }
  const float* t1 = L.q1_targ.forward(b_qin2_.data(), B);
  std::memcpy(b_tq_.data(), t1, B * sizeof(float));
  if (cfg_.twin_critics) {
    const float* t2 = L.q2_targ.forward(b_qin2_.data(), B);
    for (int j = 0; j < B; ++j) b_tq_[j] = std::min(b_tq_[j], t2[j]);
  }
  const float g = static_cast<float>(cfg_.gamma), rs = static_cast<float>(cfg_.reward_scale);
  for (int j = 0; j < B; ++j) b_y_[j] = rs * b_rew_[j] + g * (1.0f - b_done_[j]) * b_tq_[j];

  // Critics: MSE to the target, each its own Adam.
  for (int j = 0; j < B; ++j) {
    std::memcpy(&b_qin_[j * qd], &b_obs_[j * od], od * sizeof(float));
    std::memcpy(&b_qin_[j * qd + od], &b_act_[j * ad], ad * sizeof(float));
  }
  double closs = 0, qsum = 0;
  {
    const float* q = L.q1.forward(b_qin_.data(), B);
    for (int j = 0; j < B; ++j) qsum += q[j];
    closs += nn::mse_loss(q, b_y_.data(), B, b_dq_.data());
    L.q1.zero_grad();
    L.q1.backward(b_dq_.data(), nullptr);
    L.q1_opt.step(L.q1.params(), L.q1.grads());
  }
  if (cfg_.twin_critics) {
    const float* q = L.q2.forward(b_qin_.data(), B);
    closs += nn::mse_loss(q, b_y_.data(), B, b_dq_.data());
    L.q2.zero_grad();
    L.q2.backward(b_dq_.data(), nullptr);
    L.q2_opt.step(L.q2.params(), L.q2.grads());
  }
  acc.critic_loss += closs;
  acc.q_mean += qsum / B;
  ++L.updates;
  if (L.updates % cfg_.policy_delay != 0) return;

  // Actor: maximise Q1(s, pi(s)); the critic only passes dQ/da back (its weights stay put).
  const float* pi = L.actor.forward(b_obs_.data(), B);
  for (int j = 0; j < B; ++j) std::memcpy(&b_qin_[j * qd + od], &pi[j * ad], ad * sizeof(float));
  const float* q = L.q1.forward(b_qin_.data(), B);
  double qs = 0;
  for (int j = 0; j < B; ++j) qs += q[j];
  acc.actor_loss += -qs / B;
  std::fill(b_dq_.begin(), b_dq_.end(), -1.0f / static_cast<float>(B));
  L.q1.backward(b_dq_.data(), b_dqin_.data(), false);
  for (int j = 0; j < B; ++j) std::memcpy(&b_dpi_[j * ad], &b_dqin_[j * qd + od], ad * sizeof(float));
  L.actor.zero_grad();
  L.actor.backward(b_dpi_.data(), nullptr);
  L.actor_opt.step(L.actor.params(), L.actor.grads());
  ++L.actor_updates;
  ++actor_steps;

  const float tau = static_cast<float>(cfg_.tau);
  nn::polyak(L.actor_targ.params(), L.actor.params(), L.actor.size(), tau);
  nn::polyak(L.q1_targ.params(), L.q1.params(), L.q1.size(), tau);
  if (cfg_.twin_critics) nn::polyak(L.q2_targ.params(), L.q2.params(), L.q2.size(), tau);
}

// ---------------------------------------------------------------- state blob
// magic, version, has_replay, dims and action box, twin flag, RNG / noise / counters, the
// normaliser, six networks (four without twin critics), three optimisers, [replay], and an
// FNV-1a checksum of everything before it.
void Ddpg::write_state(sdk::Writer& w, uint32_t flags) const {
  const Learner& L = learner_;
  const bool replay = (flags & HLR_POLICY_SAVE_REPLAY) != 0;
  w.put<uint32_t>(kMagic);
  w.put<uint32_t>(kVersion);
  w.put<uint32_t>(replay ? 1u : 0u);
  w.put<int32_t>(obs_dim_);
  w.put<int32_t>(act_dim_);
  w.put_vector(act_low_);
  w.put_vector(act_high_);
  w.put<uint32_t>(cfg_.twin_critics ? 1u : 0u);
  for (uint64_t s : L.rng.s) w.put<uint64_t>(s);
  w.put_vector(L.ou);
  w.put<uint64_t>(L.steps);
  w.put<uint64_t>(L.updates);
  w.put<uint64_t>(L.actor_updates);
  L.norm.save(w);
  L.actor.save(w);
  L.actor_targ.save(w);
  L.q1.save(w);
  L.q1_targ.save(w);
  if (cfg_.twin_critics) {
    L.q2.save(w);
    L.q2_targ.save(w);
  }
  L.actor_opt.save(w);
  L.q1_opt.save(w);
  if (cfg_.twin_critics) L.q2_opt.save(w);
  if (replay) {
    const Replay& R = replay_;
    w.put<uint64_t>(R.capacity);
    w.put<uint64_t>(R.size);
    w.put<uint64_t>(R.head);
    // Only the filled part, each array with its length (Reader::get_vector's format).
    auto span = [&](const std::vector<float>& v, uint64_t count) {
      w.put<uint64_t>(count);
      append(w.bytes, v.data(), count);
    };
    span(R.obs, R.size * obs_dim_);
    span(R.next_obs, R.size * obs_dim_);
    span(R.act, R.size * act_dim_);
    span(R.rew, R.size);
    span(R.done, R.size);
  }
}

std::vector<uint8_t> Ddpg::save(uint32_t flags) const {
  require_bound("save");
  require((flags & ~HLR_POLICY_SAVE_REPLAY) == 0, HLR_ERR_INVALID_ARGUMENT,
          "save: unknown flags " + std::to_string(flags));
  sdk::Writer w;
  const Replay& R = replay_;
  w.bytes.reserve(64 * 1024 + ((flags & HLR_POLICY_SAVE_REPLAY) ? R.size * (2 * obs_dim_ + act_dim_ + 2) * 4 : 0));
  write_state(w, flags);
  w.seal();
  return std::move(w.bytes);
}

void Ddpg::load(const uint8_t* data, uint64_t size) {
  require_bound("load");
  const std::string what = std::string(kId) + " state";
  auto r = sdk::Reader::sealed(data, size, what);
  r.expect_magic(kMagic, kVersion);
  const uint32_t has_replay = r.get<uint32_t>();
  if (has_replay > 1) r.fail("bad replay flag");
  const int32_t od = r.get<int32_t>(), ad = r.get<int32_t>();
  if (od != obs_dim_ || ad != act_dim_)
    r.fail("spaces differ: blob has obs " + std::to_string(od) + " / action " + std::to_string(ad) +
           ", this policy is bound to " + std::to_string(obs_dim_) + " / " + std::to_string(act_dim_));
  if (r.get_vector<double>(act_dim_) != act_low_ || r.get_vector<double>(act_dim_) != act_high_)
    r.fail("action bounds differ from the bound action space");
  if (r.get<uint32_t>() != (cfg_.twin_critics ? 1u : 0u)) r.fail("twin_critics differs from this config");

  Learner L = learner_;  // same shapes; overwritten below, committed only if all of it parses
  for (uint64_t& s : L.rng.s) s = r.get<uint64_t>();
  L.ou = r.get_vector<double>(1u << 24);
  if (L.ou.size() % act_dim_ != 0 || L.ou.empty()) r.fail("bad exploration-noise state");
  L.steps = r.get<uint64_t>();
  L.updates = r.get<uint64_t>();
  L.actor_updates = r.get<uint64_t>();
  L.norm.load(r, "obs normaliser");
  L.actor.load(r, "actor");
  L.actor_targ.load(r, "target actor");
  L.q1.load(r, "critic 1");
  L.q1_targ.load(r, "target critic 1");
  if (cfg_.twin_critics) {
    L.q2.load(r, "critic 2");
    L.q2_targ.load(r, "target critic 2");
  }
  L.actor_opt.load(r, "actor optimiser");
  L.q1_opt.load(r, "critic 1 optimiser");
  if (cfg_.twin_critics) L.q2_opt.load(r, "critic 2 optimiser");

  Replay R;
  if (has_replay) {
    const uint64_t cap = r.get<uint64_t>(), n = r.get<uint64_t>(), head = r.get<uint64_t>();
    if (cap != replay_.capacity)
      r.fail("replay capacity " + std::to_string(cap) + " differs from buffer_size " + std::to_string(replay_.capacity));
    if (n > cap || head >= cap || (n < cap && head != n)) r.fail("replay size / head out of range");
    R.allocate(cap, od, ad);
    auto take = [&](std::vector<float>& v, uint64_t count) {
      std::vector<float> part = r.get_vector<float>(count);
      if (part.size() != count) r.fail("replay array length differs from its size");
      std::copy(part.begin(), part.end(), v.begin());
    };
    take(R.obs, n * od);
    take(R.next_obs, n * od);
    take(R.act, n * ad);
    take(R.rew, n);
    take(R.done, n);
    R.size = n, R.head = head;
  }
  r.expect_end();
  learner_ = L;
  if (has_replay) {
    std::swap(replay_, R);
  } else {  // the state is what was saved: an empty buffer (its memory stays allocated)
    replay_.size = 0, replay_.head = 0;
  }
}

}  // namespace hilorl::ddpg
