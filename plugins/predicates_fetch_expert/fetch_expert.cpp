// The Fetch expert pack: the paper's expert predicate (Eq. 5) and a scripted pick-and-place
// controller, both bound to the Fetch observation by feature names.
//
//   P = |x_obj - x_grip| + |y_obj - y_grip| + |z_obj - z_grip| + |g_left + g_right - t| <= err
//
// With t = the open finger gap it says "the open gripper is around the object: it can grab";
// with t = the cube's width it says "the fingers are closed on the object: it is holding it".
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "hilorl/cpp/plugin.hpp"
#include "hilorl_fetch/scripted.hpp"

namespace {

using hilorl::sdk::Error;
using hilorl::sdk::json;

const char* const kExpertDefaults = R"({
  "predicates": [
    {"name": "can_grab", "t": 0.1, "err": 0.03,
     "meaning": "the open gripper is around the object, ready to grab it"},
    {"name": "is_holding", "t": 0.05, "err": 0.012,
     "meaning": "the fingers are closed on the object: the gripper holds it"}
  ]
})";

// The eight observation features Eq. 5 reads, by name.
const char* const kFeatures[8] = {"object_x", "object_y", "object_z", "grip_x",
                                  "grip_y",   "grip_z",   "finger_left", "finger_right"};

class FetchExpertPredicates final : public hilorl::sdk::Predicates {
 public:
  FetchExpertPredicates(const hilorl::sdk::Config& cfg, hilorl::sdk::Host) : id_(cfg.id()) {
    const json& list = cfg.at("predicates");
    if (!list.is_array() || list.empty())
      throw Error(HLR_ERR_INVALID_ARGUMENT, id_ + ".predicates must be a non-empty array");
    for (size_t i = 0; i < list.size(); ++i) {
      const json& p = list[i];
      const std::string where = id_ + ".predicates[" + std::to_string(i) + "]";
      if (!p.is_object()) throw Error(HLR_ERR_INVALID_ARGUMENT, where + " must be an object");
      for (auto it = p.begin(); it != p.end(); ++it)
        if (it.key() != "name" && it.key() != "t" && it.key() != "err" && it.key() != "meaning")
          throw Error(HLR_ERR_INVALID_ARGUMENT, "unknown config key '" + where + "." + it.key() +
                                                    "' (name, t, err, meaning)");
      Rule r;
      try {
        r.name = p.at("name").get<std::string>();
        r.t = p.at("t").get<double>();
        r.err = p.at("err").get<double>();
        r.meaning = p.value("meaning", std::string());
      } catch (const json::exception& e) {
        throw Error(HLR_ERR_INVALID_ARGUMENT, where + ": " + e.what() + " (name, t and err are required)");
      }
      if (r.name.empty()) throw Error(HLR_ERR_INVALID_ARGUMENT, where + ".name is empty");
      if (!std::isfinite(r.t) || r.t < 0)
        throw Error(HLR_ERR_INVALID_ARGUMENT, where + ".t must be a finite finger gap >= 0 (m)");
      if (!std::isfinite(r.err) || r.err <= 0)
        throw Error(HLR_ERR_INVALID_ARGUMENT, where + ".err must be a finite tolerance > 0 (m)");
      for (const Rule& q : rules_)
        if (q.name == r.name) throw Error(HLR_ERR_INVALID_ARGUMENT, where + ".name '" + r.name + "' is used twice");
      rules_.push_back(r);
    }
  }

  void bind(const hilorl::sdk::Box& box) override {
    for (int k = 0; k < 8; ++k) {
      bool found = false;
      for (uint32_t i = 0; i < box.dim() && !found; ++i)
        if (box.names[i] == kFeatures[k]) idx_[k] = i, found = true;
      if (!found)
        throw Error(HLR_ERR_INVALID_ARGUMENT, id_ + ": the observation has no feature '" + kFeatures[k] +
                                                  "' (this pack reads the Fetch observation)");
    }
    dim_ = box.dim();
    infos_.clear();
    for (const Rule& r : rules_) {
      std::ostringstream text;
      text.precision(6);
      text << "|x_object - x_grip| + |y_object - y_grip| + |z_object - z_grip| + |g_left + g_right - " << r.t
           << "| <= " << r.err;
      if (!r.meaning.empty()) text << " (" << r.meaning << ")";
      hilorl::sdk::PredicateInfo info;
      info.id = "fetch_expert." + r.name;
      info.text = text.str();
      info.sources.assign(idx_, idx_ + 8);
      infos_.push_back(std::move(info));
    }
    bound_ = true;
  }
  uint32_t count() const override { return bound_ ? static_cast<uint32_t>(rules_.size()) : 0; }
  const hilorl::sdk::PredicateInfo& describe(uint32_t i) const override { return infos_.at(i); }

  void evaluate(uint32_t batch, const double* obs, double* out) override {
    if (!bound_) throw Error(HLR_ERR_STATE, id_ + ": evaluate before bind");
    const size_t n = rules_.size();
    for (uint32_t b = 0; b < batch; ++b) {
      const double* o = obs + static_cast<size_t>(b) * dim_;
      const double l1 = std::abs(o[idx_[0]] - o[idx_[3]]) + std::abs(o[idx_[1]] - o[idx_[4]]) +
                        std::abs(o[idx_[2]] - o[idx_[5]]);
      const double gap = o[idx_[6]] + o[idx_[7]];
      for (size_t k = 0; k < n; ++k) {
        const double v = l1 + std::abs(gap - rules_[k].t);
        out[b * n + k] = v <= rules_[k].err ? 1.0 : 0.0;
      }
    }
  }

 private:
  struct Rule {
    std::string name, meaning;
    double t = 0, err = 0;
  };
  std::string id_;
  std::vector<Rule> rules_;
  std::vector<hilorl::sdk::PredicateInfo> infos_;
  uint32_t idx_[8] = {};
  uint32_t dim_ = 0;
  bool bound_ = false;
};

const char* const kScriptedDefaults = R"json({"gain": 15.0, "hover": 0.06, "lift_extra": 0.04, "phase": "all"})json";

// The scripted controller as a policy (it learns nothing): a reference for rollouts and tests,
// and with a `phase` one perfect option per skill, for a planner over perfect options.
class FetchScriptedPolicy final : public hilorl::sdk::Policy {
 public:
  FetchScriptedPolicy(const hilorl::sdk::Config& cfg, hilorl::sdk::Host) : id_(cfg.id()) {
    p_.gain = cfg.get<double>("gain");
    p_.hover = cfg.get<double>("hover");
    p_.lift_extra = cfg.get<double>("lift_extra");
    const std::string bad = invalid(p_);
    if (!bad.empty()) throw Error(HLR_ERR_INVALID_ARGUMENT, id_ + "." + bad);
    try {
      phase_ = hilorl::fetch::parse_phase(cfg.get<std::string>("phase"));
    } catch (const std::invalid_argument& e) {
      throw Error(HLR_ERR_INVALID_ARGUMENT, id_ + ".phase: " + e.what());
    }
  }
  // The first parameter out of range, with its rule, or "".
  static std::string invalid(const hilorl::fetch::ScriptedParams& p) {
    if (!(p.gain > 0 && p.gain < 1000)) return "gain must be in (0, 1000)";
    if (!(p.hover >= 0 && p.hover < 0.5)) return "hover must be in [0, 0.5) m";
    if (!(p.lift_extra >= 0 && p.lift_extra < 0.5)) return "lift_extra must be in [0, 0.5) m";
    return "";
  }
  void bind(const hilorl::sdk::Box& o, const hilorl::sdk::Box& a, uint64_t) override {
    if (a.dim() != 4) throw Error(HLR_ERR_INVALID_ARGUMENT, id_ + ": needs the 4-dim Fetch action, got " + std::to_string(a.dim()));
    try {
      ix_ = hilorl::fetch::ScriptedIndex::bind(o.names);
    } catch (const std::invalid_argument& e) {
      throw Error(HLR_ERR_INVALID_ARGUMENT, id_ + ": " + e.what());
    }
    dim_ = o.dim();
    bound_ = true;
  }
  void act(uint32_t batch, const double* obs, bool, double* action) override {
    if (!bound_) throw Error(HLR_ERR_STATE, id_ + ": act before bind");
    for (uint32_t b = 0; b < batch; ++b) hilorl::fetch::scripted_action(ix_, p_, obs + size_t(b) * dim_, action + size_t(b) * 4, phase_);
  }
  void observe(const double*, const double*, double, const double*, bool) override {}
  // Fixed: no update, zero updates reported (pre-training and joint training leave it as it is).
  hlr_policy_stats update(uint32_t) override {
    hlr_policy_stats s{};
    s.critic_loss = s.actor_loss = s.q_mean = std::nan("");
    return s;
  }
  std::vector<uint8_t> save(uint32_t) const override {
    hilorl::sdk::Writer w;
    w.put<uint32_t>(0x50435446u);  // "FTCP"
    w.put<uint32_t>(2);
    w.put(p_.gain), w.put(p_.hover), w.put(p_.lift_extra);
    w.put_string(hilorl::fetch::phase_name(phase_));
    return w.bytes;
  }
  void load(const uint8_t* data, uint64_t size) override {
    hilorl::sdk::Reader r(data, size, id_ + " state");
    // Version 2 added the phase; 1 (the whole controller) still reads.
    if (r.get<uint32_t>() != 0x50435446u) r.fail("not a blob of this component (bad magic)");
    const uint32_t version = r.get<uint32_t>();
    if (version < 1 || version > 2) r.fail("unsupported format version " + std::to_string(version) + " (1 or 2)");
    hilorl::fetch::ScriptedParams p;
    p.gain = r.get<double>(), p.hover = r.get<double>(), p.lift_extra = r.get<double>();
    hilorl::fetch::ScriptedPhase phase = hilorl::fetch::ScriptedPhase::all;  // version 1: the whole controller
    if (version >= 2) {
      try {
        phase = hilorl::fetch::parse_phase(r.get_string());
      } catch (const std::invalid_argument& e) {
        r.fail(e.what());
      }
    }
    r.expect_end();
    const std::string bad = invalid(p);
    if (!bad.empty()) r.fail("bad parameters: " + bad);
    p_ = p;
    phase_ = phase;
  }

 private:
  std::string id_;
  hilorl::fetch::ScriptedParams p_;
  hilorl::fetch::ScriptedPhase phase_ = hilorl::fetch::ScriptedPhase::all;
  hilorl::fetch::ScriptedIndex ix_;
  uint32_t dim_ = 0;
  bool bound_ = false;
};

const hilorl::sdk::Component kComponents[] = {
    hilorl::sdk::predicates_component<FetchExpertPredicates>(
        "predicates.fetch_expert",
        "The paper's Fetch expert predicates (Eq. 5): L1 object-gripper distance plus the finger-gap "
        "term within a tolerance, for the gaps of 'can grab' and 'is holding'.",
        kExpertDefaults, R"json({"predicates": "the expert predicates: [{\"name\", \"t\" (the L1 object-gripper distance bound), \"err\" (the finger-gap tolerance), \"meaning\"}, ...] (Eq. 5)"})json"),
    hilorl::sdk::policy_component<FetchScriptedPolicy>(
        "policy.fetch_scripted",
        "A scripted Fetch pick-and-place controller (above the cube, open, descend, close, lift, carry). "
        "phase: 'all' (the whole task) or one skill ('approach', 'grab', 'lift', 'reach'), which does only "
        "that part and stands still outside it: a perfect option. Fixed: update() changes nothing and "
        "reports zero updates.",
        kScriptedDefaults,
        R"({"gain": "the proportional gain from position error to the motion command", "hover": "m above the cube the gripper comes to before it descends", "lift_extra": "m above the lift height the cube is raised to", "phase": "\"all\" (the whole task) or one skill: \"approach\", \"grab\", \"lift\" or \"reach\""})")};

}  // namespace

HLR_SDK_PLUGIN("hilorl-fetch-expert", "0.1.0", kComponents)
