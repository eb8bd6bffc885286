// Small, correct model components written with the C++ helper, compiled once per variant into
// a plugin with at most one deliberate defect:
//   MODELS_OK            predicates.soft_sign + policy.linear + planner.tanh, all correct
//   PRED_RANGE           truth values up to 1.5                    -> predicates.range fails
//   PRED_BATCH           rows of a batch read row 0's feature 0    -> predicates.batch fails
//   POLICY_BAD_BLOB      load pads short blobs instead of failing  -> policy.bad_blobs fails
//   POLICY_BOUNDS        actions in [-1, 1] whatever the bounds    -> policy.bounds fails
//   PLANNER_WRONG_GRAD   backward forgets tanh' in the hidden layer -> planner.gradient fails
//   PLANNER_NO_ACCUM     backward overwrites instead of adding     -> planner.gradient fails
#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "hilorl/cpp/plugin.hpp"

namespace {

using namespace hilorl::sdk;

struct Rng {  // splitmix64 + Box-Muller: portable, seedable
  uint64_t s = 0;
  uint64_t next() {
    uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return (next() >> 11) * (1.0 / 9007199254740992.0); }
  double normal() {
    double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
};

// Map a feature into about [-1, 1] using its bounds (finite) or a fixed scale (infinite).
double normalise(double v, double lo, double hi) {
  double z = std::isfinite(lo) && std::isfinite(hi) && hi > lo ? 2 * (v - lo) / (hi - lo) - 1 : v / 10;
  return std::clamp(z, -10.0, 10.0);
}

// ------------------------------------------------------------------ predicates.soft_sign
// One soft predicate per feature: sigmoid(sharpness * z_i), "feature above the middle of its range".
class SoftSign final : public Predicates {
 public:
  SoftSign(const Config& c, Host) : k_(c.get<double>("sharpness")) {
    require(k_ > 0 && std::isfinite(k_), HLR_ERR_INVALID_ARGUMENT, "predicates.soft_sign.sharpness must be > 0");
  }
  void bind(const Box& b) override {
    require(b.dim() > 0, HLR_ERR_INVALID_ARGUMENT, "bind: empty observation space");
    box_ = b;
    info_.clear();
    for (uint32_t i = 0; i < b.dim(); ++i)
      info_.push_back({"above_mid(" + b.names[i] + ")", b.names[i] + " is above the middle of its range", {i}});
  }
  uint32_t count() const override { return box_.dim(); }
  const PredicateInfo& describe(uint32_t i) const override { return info_.at(i); }
  void evaluate(uint32_t batch, const double* obs, double* out) override {
    const uint32_t d = box_.dim();
    for (uint32_t r = 0; r < batch; ++r)
      for (uint32_t i = 0; i < d; ++i) {
        double x = obs[size_t(r) * d + i];
#ifdef PRED_BATCH
        if (i == 0) x = obs[0];  // the defect: every row reads row 0
#endif
        double v = 1.0 / (1.0 + std::exp(-k_ * normalise(x, box_.low[i], box_.high[i])));
#ifdef PRED_RANGE
        v *= 1.5;  // the defect: not a truth value any more
#endif
        out[size_t(r) * d + i] = v;
      }
  }

 private:
  double k_;
  Box box_;
  std::vector<PredicateInfo> info_;
};

// ------------------------------------------------------------------ policy.linear
// a = lo + (tanh(W z + b) + 1) / 2 * (hi - lo); exploration adds Gaussian noise before the tanh.
// Learning: reward-weighted regression of the squashed output towards the stored actions.
class LinearPolicy final : public Policy {
 public:
  LinearPolicy(const Config& c, Host)
      : sigma_(c.get<double>("sigma")), lr_(c.get<double>("learning_rate")), cap_(c.get<uint32_t>("replay")) {
    require(cap_ > 0, HLR_ERR_INVALID_ARGUMENT, "policy.linear.replay must be > 0");
  }
  void bind(const Box& o, const Box& a, uint64_t seed) override {
    obs_ = o, act_ = a;
    rng_.s = seed;
    w_.assign(size_t(a.dim()) * o.dim(), 0.0);
    b_.assign(a.dim(), 0.0);
    for (auto& v : w_) v = 0.3 * rng_.normal();
    z_.resize(o.dim());
    pre_.resize(a.dim());
  }
  void act(uint32_t batch, const double* obs, bool explore, double* action) override {
    const uint32_t od = obs_.dim(), ad = act_.dim();
    for (uint32_t r = 0; r < batch; ++r) {
      forward(obs + size_t(r) * od);
      for (uint32_t j = 0; j < ad; ++j) {
        double u = std::tanh(pre_[j] + (explore ? sigma_ * rng_.normal() : 0.0));
#ifdef POLICY_BOUNDS
        action[size_t(r) * ad + j] = u;  // the defect: assumes every action lies in [-1, 1]
#else
        action[size_t(r) * ad + j] = act_.low[j] + (u + 1) / 2 * (act_.high[j] - act_.low[j]);
#endif
      }
    }
  }
  void observe(const double* o, const double* a, double r, const double*, bool) override {
    const uint32_t od = obs_.dim(), ad = act_.dim();
    size_t row = od + ad + 1;
    if (replay_.size() < size_t(cap_) * row) replay_.resize(replay_.size() + row);
    double* dst = replay_.data() + (head_ % cap_) * row;
    std::copy(o, o + od, dst);
    for (uint32_t j = 0; j < ad; ++j)  // the target in tanh space
      dst[od + j] = std::clamp(2 * (a[j] - act_.low[j]) / (act_.high[j] - act_.low[j]) - 1, -0.999, 0.999);
    dst[od + ad] = r;
    ++head_;
  }
  hlr_policy_stats update(uint32_t n) override {
    hlr_policy_stats st{sizeof(hlr_policy_stats), 0, total_, NAN, NAN, NAN};
    const uint32_t od = obs_.dim(), ad = act_.dim();
    const size_t row = od + ad + 1, size = replay_.size() / row;
    if (size < 8) return st;
    double loss = 0, rsum = 0;
    for (uint32_t k = 0; k < n; ++k) {
      const double* t = replay_.data() + (rng_.next() % size) * row;
      forward(t);
      double weight = std::exp(std::clamp(t[od + ad], -5.0, 5.0));
      for (uint32_t j = 0; j < ad; ++j) {
        double u = std::tanh(pre_[j]), e = u - t[od + j];
        loss += weight * e * e;
        double g = lr_ * weight * 2 * e * (1 - u * u);
        for (uint32_t i = 0; i < od; ++i) w_[size_t(j) * od + i] -= g * z_[i];
        b_[j] -= g;
      }
      rsum += t[od + ad];
    }
    total_ += n;
    st.updates = n;
    st.total_updates = total_;
    st.critic_loss = st.actor_loss = loss / n;
    st.q_mean = rsum / n;
    return st;
  }
  std::vector<uint8_t> save(uint32_t flags) const override {
    Writer w;
    w.put<uint32_t>(0x4c504f31u);  // "LPO1"
    w.put<uint32_t>(1);
    w.put<uint32_t>(obs_.dim());
    w.put<uint32_t>(act_.dim());
    w.put_vector(w_);
    w.put_vector(b_);
    w.put(rng_.s);
    w.put(total_);
    bool replay = flags & HLR_POLICY_SAVE_REPLAY;
    w.put<uint8_t>(replay ? 1 : 0);
    if (replay) {
      w.put_vector(replay_);
      w.put(head_);
    }
    return w.bytes;
  }
  void load(const uint8_t* data, uint64_t size) override {
#ifdef POLICY_BAD_BLOB
    // The defect: a short blob is "completed" from the current state instead of rejected.
    std::vector<uint8_t> full = save(0);
    if (size < full.size()) {
      std::memcpy(full.data(), data, size);
      data = full.data(), size = full.size();
    }
#endif
    Reader r(data, size, "policy.linear state");
    r.expect_magic(0x4c504f31u, 1);
    if (r.get<uint32_t>() != obs_.dim() || r.get<uint32_t>() != act_.dim()) r.fail("saved for other spaces");
    auto w = r.get_vector<double>(w_.size()), b = r.get_vector<double>(b_.size());
    if (w.size() != w_.size() || b.size() != b_.size()) r.fail("parameter count differs");
    uint64_t s = r.get<uint64_t>(), total = r.get<uint64_t>();
    uint8_t replay = r.get<uint8_t>();
    std::vector<double> buf = replay_;
    uint64_t head = head_;
    if (replay) {
      buf = r.get_vector<double>(size_t(cap_) * (obs_.dim() + act_.dim() + 1));
      head = r.get<uint64_t>();
    }
    r.expect_end();
    for (double v : w) require(std::isfinite(v), HLR_ERR_CORRUPT, "policy.linear state: non-finite weight");
    for (double v : b) require(std::isfinite(v), HLR_ERR_CORRUPT, "policy.linear state: non-finite bias");
    w_ = w, b_ = b, rng_.s = s, total_ = total, replay_ = buf, head_ = head;
  }

 private:
  void forward(const double* o) {
    const uint32_t od = obs_.dim(), ad = act_.dim();
    for (uint32_t i = 0; i < od; ++i) z_[i] = normalise(o[i], obs_.low[i], obs_.high[i]);
    for (uint32_t j = 0; j < ad; ++j) {
      double s = b_[j];
      for (uint32_t i = 0; i < od; ++i) s += w_[size_t(j) * od + i] * z_[i];
      pre_[j] = s;
    }
  }
  double sigma_, lr_;
  uint32_t cap_;
  Box obs_, act_;
  Rng rng_;
  std::vector<double> w_, b_, z_, pre_, replay_;
  uint64_t head_ = 0, total_ = 0;
};

// ------------------------------------------------------------------ planner.tanh
// logits = (W2 (m * tanh(W1 p + b1)) + b2) / T; in train mode m = 1 + noise * N(0, 1) per
// hidden unit, drawn from noise_seed (a smooth function of the parameters for a fixed seed).
class TanhPlanner final : public Planner {
 public:
  TanhPlanner(const Config& c, Host) : hidden_(c.get<uint32_t>("hidden")), noise0_(c.get<double>("noise")) {
    require(hidden_ > 0, HLR_ERR_INVALID_ARGUMENT, "planner.tanh.hidden must be > 0");
    sched_ = initial();
  }
  void bind(uint32_t inputs, uint32_t options, uint64_t seed) override {
    in_ = inputs, out_ = options;
    theta_.assign(size_t(hidden_) * in_ + hidden_ + size_t(out_) * hidden_ + out_, 0.0);
    grad_.assign(theta_.size(), 0.0);
    Rng r{seed};
    for (auto& v : theta_) v = 0.5 * r.normal();
  }
  hlr_planner_params params() override {
    return {sizeof(hlr_planner_params), theta_.size(), theta_.data(), grad_.data()};
  }
  void forward(uint32_t batch, const double* p, bool train, uint64_t noise_seed, double* logits) override {
    batch_ = batch;
    in_cache_.assign(p, p + size_t(batch) * in_);
    h_.assign(size_t(batch) * hidden_, 0.0);
    m_.assign(h_.size(), 1.0);
    Rng r{noise_seed};
    const double* W1 = theta_.data();
    const double *b1 = W1 + size_t(hidden_) * in_, *W2 = b1 + hidden_, *b2 = W2 + size_t(out_) * hidden_;
    for (uint32_t k = 0; k < batch; ++k) {
      for (uint32_t j = 0; j < hidden_; ++j) {
        double s = b1[j];
        for (uint32_t i = 0; i < in_; ++i) s += W1[size_t(j) * in_ + i] * p[size_t(k) * in_ + i];
        h_[size_t(k) * hidden_ + j] = std::tanh(s);
        if (train) m_[size_t(k) * hidden_ + j] = 1.0 + sched_.noise * r.normal();
      }
      for (uint32_t o = 0; o < out_; ++o) {
        double s = b2[o];
        for (uint32_t j = 0; j < hidden_; ++j) s += W2[size_t(o) * hidden_ + j] * h_[size_t(k) * hidden_ + j] * m_[size_t(k) * hidden_ + j];
        logits[size_t(k) * out_ + o] = s / sched_.temperature;
      }
    }
    trained_ = train;
  }
  void backward(const double* dl) override {
    require(trained_, HLR_ERR_STATE, "backward needs a train-mode forward first");
#ifdef PLANNER_NO_ACCUM
    std::fill(grad_.begin(), grad_.end(), 0.0);  // the defect: overwrites what the core accumulated
#endif
    const double* W1 = theta_.data();
    const double *b1 = W1 + size_t(hidden_) * in_, *W2 = b1 + hidden_;
    (void)b1;
    double* gW1 = grad_.data();
    double *gb1 = gW1 + size_t(hidden_) * in_, *gW2 = gb1 + hidden_, *gb2 = gW2 + size_t(out_) * hidden_;
    const double T = sched_.temperature;
    for (uint32_t k = 0; k < batch_; ++k) {
      for (uint32_t o = 0; o < out_; ++o) {
        double g = dl[size_t(k) * out_ + o] / T;
        gb2[o] += g;
        for (uint32_t j = 0; j < hidden_; ++j) gW2[size_t(o) * hidden_ + j] += g * h_[size_t(k) * hidden_ + j] * m_[size_t(k) * hidden_ + j];
      }
      for (uint32_t j = 0; j < hidden_; ++j) {
        double dh = 0;
        for (uint32_t o = 0; o < out_; ++o) dh += dl[size_t(k) * out_ + o] / T * W2[size_t(o) * hidden_ + j];
        dh *= m_[size_t(k) * hidden_ + j];
        double h = h_[size_t(k) * hidden_ + j];
#ifdef PLANNER_WRONG_GRAD
        double dpre = dh;  // the defect: tanh' = 1 - h^2 forgotten
        (void)h;
#else
        double dpre = dh * (1 - h * h);
#endif
        gb1[j] += dpre;
        for (uint32_t i = 0; i < in_; ++i) gW1[size_t(j) * in_ + i] += dpre * in_cache_[size_t(k) * in_ + i];
      }
    }
  }
  hlr_planner_schedule schedule(uint32_t event, bool succeeded) override {
    if (event == HLR_SCHEDULE_RESTART) {
      uint32_t r = sched_.restarts + 1;
      sched_ = initial();
      sched_.restarts = r;
    } else if (event == HLR_SCHEDULE_EPOCH) {
      sched_.noise *= succeeded ? 0.5 : 0.9;
      sched_.temperature = std::max(0.1, sched_.temperature * 0.95);
    } else {
      throw Error(HLR_ERR_INVALID_ARGUMENT, "schedule: unknown event " + std::to_string(event));
    }
    return sched_;
  }
  Explanation explain(uint32_t option) const override {
    require(option < out_, HLR_ERR_INVALID_ARGUMENT, "explain: option " + std::to_string(option) + " out of range");
    // The two inputs with the largest path weight |W2[o, j]| |W1[j, i]| to this option.
    std::vector<std::pair<double, uint32_t>> score;
    const double* W1 = theta_.data();
    const double* W2 = W1 + size_t(hidden_) * in_ + hidden_;
    for (uint32_t i = 0; i < in_; ++i) {
      double s = 0;
      for (uint32_t j = 0; j < hidden_; ++j) s += std::fabs(W2[size_t(option) * hidden_ + j]) * std::fabs(W1[size_t(j) * in_ + i]);
      score.emplace_back(-s, i);
    }
    std::sort(score.begin(), score.end());
    Explanation e;
    for (size_t k = 0; k < std::min<size_t>(2, score.size()); ++k) e.indices.push_back(score[k].second);
    e.formula = "p" + std::to_string(e.indices[0]) + (e.indices.size() > 1 ? " & p" + std::to_string(e.indices[1]) : "");
    return e;
  }
  std::vector<uint8_t> save() const override {
    Writer w;
    w.put<uint32_t>(0x54504c31u);  // "TPL1"
    w.put<uint32_t>(1);
    w.put(in_), w.put(out_), w.put(hidden_);
    w.put_vector(theta_);
    w.put(sched_);
    return w.bytes;
  }
  void load(const uint8_t* data, uint64_t size) override {
    Reader r(data, size, "planner.tanh state");
    r.expect_magic(0x54504c31u, 1);
    uint32_t in = r.get<uint32_t>(), out = r.get<uint32_t>(), hid = r.get<uint32_t>();
    if (in != in_ || out != out_ || hid != hidden_) r.fail("saved for another shape");
    auto theta = r.get_vector<double>(theta_.size());
    if (theta.size() != theta_.size()) r.fail("parameter count differs");
    auto sched = r.get<hlr_planner_schedule>();
    r.expect_end();
    for (double v : theta) require(std::isfinite(v), HLR_ERR_CORRUPT, "planner.tanh state: non-finite parameter");
    require(std::isfinite(sched.temperature) && sched.temperature > 0 && std::isfinite(sched.noise), HLR_ERR_CORRUPT,
            "planner.tanh state: bad schedule");
    std::copy(theta.begin(), theta.end(), theta_.begin());  // keep the buffers the core holds
    sched_ = sched;
  }

 private:
  hlr_planner_schedule initial() const { return {sizeof(hlr_planner_schedule), 1.0, noise0_, 0.0, 0}; }
  uint32_t hidden_, in_ = 0, out_ = 0, batch_ = 0;
  double noise0_;
  hlr_planner_schedule sched_;
  std::vector<double> theta_, grad_, in_cache_, h_, m_;
  bool trained_ = false;
};

const hilorl::sdk::Component kComponents[] = {
#if defined(MODELS_OK) || defined(PRED_RANGE) || defined(PRED_BATCH)
    predicates_component<SoftSign>("predicates.soft_sign", "Soft 'above the middle' predicates, one per feature.",
                                   R"({"sharpness": 4.0})"),
#endif
#if defined(MODELS_OK) || defined(POLICY_BAD_BLOB) || defined(POLICY_BOUNDS)
    policy_component<LinearPolicy>("policy.linear", "A tanh-linear policy with reward-weighted regression.",
                                   R"({"sigma": 0.3, "learning_rate": 0.01, "replay": 512})"),
#endif
#if defined(MODELS_OK) || defined(PLANNER_WRONG_GRAD) || defined(PLANNER_NO_ACCUM)
    planner_component<TanhPlanner>("planner.tanh", "A one-hidden-layer tanh planner with multiplicative noise.",
                                   R"({"hidden": 4, "noise": 0.1})"),
#endif
};

}  // namespace

HLR_SDK_PLUGIN("broken-models", "1.0.0", kComponents)
