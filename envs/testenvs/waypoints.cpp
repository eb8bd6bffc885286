// env.waypoints: a point in the plane must reach waypoint A, then waypoint B (and, with
// "key": true, first a key K: K -> A -> B). The logical structure is known exactly, so the
// synthesised automaton can be checked against the ground truth:
//   start --go_to_a--> visited A --go_to_b--> at B (accepting)            (no key)
//   start --go_to_k--> has K --go_to_a--> visited A --go_to_b--> at B     (key)
//
// Observation (metres in a 2 x 2 box): x, y; for each waypoint w in (A, B[, K]) the offset
// (dx_w, dy_w) = w - p and the distance d_w; then the flags visited_a (and has_key).
// Action: a velocity command in [-1, 1]^2; the point moves by speed * action per step.
// Reward: +1 when A is reached (after K with the key), +1 when B is reached after A (success,
// terminated). Skills: go_to_<w>, each with a shaped reward (progress towards w) and done = w
// reached.
#include "hilorl/cpp/rng.hpp"
#include <array>
#include <cmath>
#include <cstring>

#include "hilorl/cpp/plugin.hpp"

namespace {

using namespace hilorl::sdk;

constexpr const char* kDefaults = R"({
  "key": false,
  "speed": 0.1,
  "radius": 0.15,
  "max_steps": 60,
  "min_separation": 0.6,
  "initiation": false
})";

using Rng = hilorl::sdk::Rng;

class Waypoints final : public Env {
 public:
  Waypoints(const Config& cfg, Host)
      : key_(cfg.get<bool>("key")),
        speed_(cfg.get<double>("speed")),
        radius_(cfg.get<double>("radius")),
        max_steps_(cfg.get<uint32_t>("max_steps")),
        min_sep_(cfg.get<double>("min_separation")),
        initiation_(cfg.get<bool>("initiation")) {
    require(speed_ > 0 && speed_ <= 1, HLR_ERR_INVALID_ARGUMENT, "env.waypoints.speed must be in (0, 1]");
    require(radius_ > 0 && radius_ < 0.5, HLR_ERR_INVALID_ARGUMENT, "env.waypoints.radius must be in (0, 0.5)");
    require(max_steps_ > 0, HLR_ERR_INVALID_ARGUMENT, "env.waypoints.max_steps must be > 0");
    require(min_sep_ >= 0 && min_sep_ <= 1, HLR_ERR_INVALID_ARGUMENT, "env.waypoints.min_separation must be in [0, 1]");
    n_wp_ = key_ ? 3 : 2;
  }

  EnvSpec spec() const override {
    EnvSpec s;
    std::vector<double> lo, hi;
    std::vector<std::string> names, docs;
    auto add = [&](const std::string& n, double l, double h, const std::string& doc) {
      names.push_back(n);
      lo.push_back(l);
      hi.push_back(h);
      docs.push_back(doc);
    };
    add("x", -1, 1, "the point's x");
    add("y", -1, 1, "the point's y");
    for (int w = 0; w < n_wp_; ++w) {
      std::string c = wp_name(w);
      add("dx_" + c, -2, 2, "waypoint " + c + "'s x minus the point's");
      add("dy_" + c, -2, 2, "waypoint " + c + "'s y minus the point's");
      add("d_" + c, 0, 3, "the distance to waypoint " + c + " (reached below radius)");
    }
    add("visited_a", 0, 1, "1 once A has been reached this episode");
    if (key_) add("has_key", 0, 1, "1 once the key K has been reached this episode");
    s.observation = Box(lo, hi, names);
    s.observation.docs = docs;
    s.action = Box({-1, -1}, {1, 1}, {"vx", "vy"});
    s.action.docs = {"the point moves by speed x this in x per step", "the same in y"};
    s.max_episode_steps = max_steps_;
    s.can_save = s.can_render = true;
    s.initiation = initiation_;
    s.metric_names = {"success", "visited_a", "has_key", "steps"};
    s.success_metric = "success";
    if (key_) s.skills.push_back({"go_to_k", "Move to the key K."});
    s.skills.push_back({"go_to_a", "Move to waypoint A."});
    s.skills.push_back({"go_to_b", "Move to waypoint B."});
    s.predicate_hints = {{"predicates.interval", default_predicates()}};
    return s;
  }

  void reset(uint64_t seed, double* obs) override {
    Rng rng{seed};
    place(rng);
    visited_a_ = has_key_ = success_ = false;
    write_obs(obs);
  }

  void skill_reset(uint32_t skill, uint64_t seed, double* obs) override {
    Rng rng{seed ^ 0x5eedull};
    place(rng);
    visited_a_ = has_key_ = success_ = false;
    // Each skill starts where it is needed: go_to_a after the key, go_to_b after A.
    int target = skill_target(skill);
    if (key_ && target >= 0) has_key_ = true;
    if (target == 1) visited_a_ = true;
    write_obs(obs);
  }

  // With "initiation": each skill may start only in its stage (the key first, then A, then B).
  void skill_available(bool* out) const override {
    const uint32_t n = static_cast<uint32_t>(n_wp_);
    for (uint32_t k = 0; k < n; ++k) {
      const int w = skill_target(k);
      out[k] = w < 0 ? !has_key_ : w == 0 ? (!key_ || has_key_) && !visited_a_ : visited_a_;
    }
  }

  StepResult step(const double* a, double* obs) override {
    prev_ = p_;
    p_[0] = std::clamp(p_[0] + speed_ * a[0], -1.0, 1.0);
    p_[1] = std::clamp(p_[1] + speed_ * a[1], -1.0, 1.0);
    StepResult r;
    if (key_ && !has_key_ && dist(2) < radius_) has_key_ = true;
    if (!visited_a_ && (!key_ || has_key_) && dist(0) < radius_) {
      visited_a_ = true;
      r.reward += 1.0;
    }
    if (visited_a_ && dist(1) < radius_) {
      success_ = true;
      r.reward += 1.0;
      r.terminated = true;
    }
    write_obs(obs);
    return r;
  }

  void metrics(double* out) const override {
    out[0] = success_ ? 1 : 0;
    out[1] = visited_a_ ? 1 : 0;
    out[2] = has_key_ ? 1 : 0;
    out[3] = elapsed_steps();
  }

  void skill_status(uint32_t skill, double* reward, uint32_t* done) const override {
    int w = skill_target(skill) < 0 ? 2 : skill_target(skill);
    double before = std::hypot(wp_[w][0] - prev_[0], wp_[w][1] - prev_[1]);
    double now = dist(w);
    *done = now < radius_ ? 1u : 0u;
    // Progress towards the waypoint in units of one full step, a bonus on arrival.
    *reward = (before - now) / speed_ + (*done ? 1.0 : 0.0);
  }

  std::vector<uint8_t> save_state() const override {
    Writer w;
    w.put<uint32_t>(0x57505431u);  // "WPT1"
    w.put(p_);
    w.put(prev_);
    w.put(wp_);
    w.put<uint8_t>(visited_a_);
    w.put<uint8_t>(has_key_);
    w.put<uint8_t>(success_);
    return w.bytes;
  }
  void restore_state(const uint8_t* data, uint64_t size) override {
    Reader r(data, size, "env.waypoints state");
    if (r.get<uint32_t>() != 0x57505431u) r.fail("not a waypoints state");
    auto p = r.get<decltype(p_)>();
    auto prev = r.get<decltype(prev_)>();
    auto wp = r.get<decltype(wp_)>();
    bool va = r.get<uint8_t>(), hk = r.get<uint8_t>(), su = r.get<uint8_t>();
    r.expect_end();
    p_ = p, prev_ = prev, wp_ = wp, visited_a_ = va, has_key_ = hk, success_ = su;
  }

  std::string render_svg() const override {
    auto X = [](double v) { return std::to_string(100 + 90 * v); };
    std::string s = R"(<svg xmlns="http://www.w3.org/2000/svg" width="200" height="200" viewBox="0 0 200 200">)"
                    R"(<rect x="10" y="10" width="180" height="180" fill="#f8f8f8" stroke="#888"/>)";
    for (int w = 0; w < n_wp_; ++w)
      s += "<circle cx=\"" + X(wp_[w][0]) + "\" cy=\"" + X(-wp_[w][1]) + "\" r=\"" + std::to_string(90 * radius_) +
           "\" fill=\"none\" stroke=\"#2a6\"/><text x=\"" + X(wp_[w][0]) + "\" y=\"" + X(-wp_[w][1]) +
           "\" font-size=\"10\">" + wp_name(w) + "</text>";
    s += "<circle cx=\"" + X(p_[0]) + "\" cy=\"" + X(-p_[1]) + "\" r=\"4\" fill=\"#c33\"/></svg>";
    return s;
  }

 private:
  static std::string wp_name(int w) { return w == 0 ? "a" : w == 1 ? "b" : "k"; }
  // The waypoint index a skill drives to (2 = the key), or -1 for the key skill.
  int skill_target(uint32_t skill) const {
    if (key_) return skill == 0 ? -1 : static_cast<int>(skill) - 1;
    return static_cast<int>(skill);
  }
  double dist(int w) const { return std::hypot(wp_[w][0] - p_[0], wp_[w][1] - p_[1]); }

  // Start and waypoints uniformly in the box, pairwise at least min_separation apart.
  void place(Rng& rng) {
    std::array<std::array<double, 2>, 4> pts{};
    for (int i = 0; i <= n_wp_; ++i) {
      for (int tries = 0;; ++tries) {
        pts[i] = {rng.uniform(-0.9, 0.9), rng.uniform(-0.9, 0.9)};
        bool ok = true;
        for (int j = 0; j < i; ++j)
          ok = ok && std::hypot(pts[i][0] - pts[j][0], pts[i][1] - pts[j][1]) >= min_sep_;
        if (ok || tries > 1000) break;
      }
    }
    p_ = prev_ = pts[0];
    for (int w = 0; w < n_wp_; ++w) wp_[w] = pts[w + 1];
  }

  void write_obs(double* o) const {
    int k = 0;
    o[k++] = p_[0];
    o[k++] = p_[1];
    for (int w = 0; w < n_wp_; ++w) {
      o[k++] = wp_[w][0] - p_[0];
      o[k++] = wp_[w][1] - p_[1];
      o[k++] = dist(w);
    }
    o[k++] = visited_a_ ? 1 : 0;
    if (key_) o[k++] = has_key_ ? 1 : 0;
  }

  std::string default_predicates() const {
    std::string r = std::to_string(radius_);
    std::string s = R"({"predicates": [)";
    for (int w = 0; w < n_wp_; ++w)
      s += R"({"name": "near_)" + wp_name(w) + R"(", "transform": "x", "features": ["d_)" + wp_name(w) +
           R"("], "edges": [0, )" + r + R"(, "inf"]},)";
    const int flags = 2 + 3 * n_wp_;  // index of visited_a, then has_key
    s += R"({"name": "visited_a", "flag": )" + std::to_string(flags) + "}";
    if (key_) s += R"(, {"name": "has_key", "flag": )" + std::to_string(flags + 1) + "}";
    return s + "]}";
  }

  bool key_;
  double speed_, radius_;
  uint32_t max_steps_;
  double min_sep_;
  bool initiation_;
  int n_wp_;
  std::array<double, 2> p_{}, prev_{};
  std::array<std::array<double, 2>, 3> wp_{};
  bool visited_a_ = false, has_key_ = false, success_ = false;
};

const hilorl::sdk::Component kComponents[] = {hilorl::sdk::env_component<Waypoints>(
    "env.waypoints", "A point that must reach waypoint A, then B (optionally a key first); a known automaton.",
    kDefaults, R"json({"key": "a key K must be reached first (K -> A -> B, three skills)", "speed": "the distance one step moves at full action", "radius": "a waypoint is reached within this distance", "max_steps": "the episode's step limit", "min_separation": "the start and the waypoints are drawn at least this far apart, in [0, 1]", "initiation": "declare initiation sets: each skill may start only in its stage"})json")};

}  // namespace

HLR_SDK_PLUGIN("hilorl-testenvs", "0.1.0", kComponents)
