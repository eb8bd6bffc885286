// hilorl ABI helper: the C++ interfaces of the four component kinds (Env, Predicates, Policy,
// Planner), the spaces and results they exchange, and the host's services. A plugin implements
// one of these classes; hilorl/cpp/adapters.hpp turns it into the C tables. Header-only.
#ifndef HILORL_CPP_INTERFACES_HPP
#define HILORL_CPP_INTERFACES_HPP

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "hilorl/cpp/error.hpp"
#include "hilorl/plugin.h"

namespace hilorl::sdk {

// The host's services, wrapped.
class Host {
 public:
  explicit Host(const hlr_host* h) : h_(h) {}
  void log(uint32_t level, const char* source, const std::string& msg) const {
    if (h_ && h_->log) h_->log(h_->ctx, level, source, msg.c_str());
  }
  // A host extension by id (hilorl/ext/host_config.h), or nullptr from a host without it (a host
  // older than ABI 1.2 has no get_extension at all).
  const void* extension(const char* id) const {
    const bool has = h_ && h_->struct_size >= offsetof(hlr_host, get_extension) + sizeof h_->get_extension;
    return has && h_->get_extension ? h_->get_extension(h_->ctx, id) : nullptr;
  }
  const hlr_host* raw() const { return h_; }

 private:
  const hlr_host* h_;
};

// A box space that owns its arrays and hands out a C view.
struct Box {
  std::vector<double> low, high;
  std::vector<std::string> names;
  // What each element means, one line each (hilorl.env.space-docs/1); empty = undocumented.
  std::vector<std::string> docs;
  Box() = default;
  Box(std::vector<double> lo, std::vector<double> hi, std::vector<std::string> nm)
      : low(std::move(lo)), high(std::move(hi)), names(std::move(nm)) {
    if (low.size() != high.size() || low.size() != names.size())
      throw Error(HLR_ERR_INTERNAL, "Box: low, high and names differ in size");
  }
  explicit Box(const hlr_box& b) {
    for (uint32_t i = 0; i < b.dim; ++i) {
      low.push_back(b.low[i]);
      high.push_back(b.high[i]);
      // append, not "x" + string: GCC 12 warns falsely (-Wrestrict) on the latter at -O3
      names.emplace_back(b.names && b.names[i] ? std::string(b.names[i]) : std::string("x").append(std::to_string(i)));
    }
  }
  uint32_t dim() const { return static_cast<uint32_t>(low.size()); }
  // The view points into this Box (and into `ptrs`, which must outlive the view).
  hlr_box view(std::vector<const char*>& ptrs) const {
    ptrs.clear();
    for (const auto& n : names) ptrs.push_back(n.c_str());
    return hlr_box{sizeof(hlr_box), dim(), low.data(), high.data(), ptrs.data()};
  }
};

struct SkillInfo {
  std::string name, description;
};

// A predicate generator and its config for the task (hilorl.env.predicate-hints/1).
struct PredicateHint {
  std::string component, config_json;
};

// What an environment is and which extensions (hilorl/ext/env.h) the adapter offers for it.
struct EnvSpec {
  Box observation, action;
  uint32_t max_episode_steps = 0;
  std::vector<std::string> metric_names;
  std::vector<SkillInfo> skills;  // hilorl.env.skills/1 when not empty: skill_reset, skill_status
  bool initiation = false;        // hilorl.env.initiation/1: skill_available
  bool can_save = false;          // hilorl.env.state/1: save_state, restore_state
  bool can_render = false;        // hilorl.env.render-svg/1: render_svg
  std::vector<PredicateHint> predicate_hints;  // hilorl.env.predicate-hints/1 when not empty
  std::string success_metric;                  // "" = none
};

struct StepResult {
  double reward = 0;
  bool terminated = false;
  bool truncated = false;
};

class Env {
 public:
  virtual ~Env() = default;
  virtual EnvSpec spec() const = 0;  // called once, right after construction
  virtual void reset(uint64_t seed, double* obs) = 0;
  // `action` is finite and within the bounds (the adapter checks and clips).
  virtual StepResult step(const double* action, double* obs) = 0;
  virtual void metrics(double* out) const = 0;
  virtual void skill_reset(uint32_t, uint64_t, double*) {
    throw Error(HLR_ERR_UNSUPPORTED, "this environment has no skills");
  }
  virtual void skill_status(uint32_t, double*, uint32_t*) const {
    throw Error(HLR_ERR_UNSUPPORTED, "this environment has no skills");
  }
  // Initiation sets (set EnvSpec::initiation): out[k] = whether skill k may start
  // in the current state; at least one must (the host and the conformance kit check it).
  virtual void skill_available(bool*) const {
    throw Error(HLR_ERR_UNSUPPORTED, "this environment declares no initiation sets");
  }
  virtual std::vector<uint8_t> save_state() const {
    throw Error(HLR_ERR_UNSUPPORTED, "save_state is not supported");
  }
  virtual void restore_state(const uint8_t*, uint64_t) {
    throw Error(HLR_ERR_UNSUPPORTED, "restore_state is not supported");
  }
  virtual std::string render_svg() const { throw Error(HLR_ERR_UNSUPPORTED, "render is not supported"); }
  // Steps taken in the current episode, maintained by the adapter (for envs that need it).
  uint32_t elapsed_steps() const { return elapsed_; }

 private:
  template <class T>
  friend struct EnvAdapter;
  uint32_t elapsed_ = 0;
};

struct PredicateInfo {
  std::string id, text;
  std::vector<uint32_t> sources;
};

class Predicates {
 public:
  virtual ~Predicates() = default;
  virtual void bind(const Box& observation) = 0;
  virtual uint32_t count() const = 0;
  virtual const PredicateInfo& describe(uint32_t i) const = 0;
  virtual void evaluate(uint32_t batch, const double* obs, double* out) = 0;
};

class Policy {
 public:
  virtual ~Policy() = default;
  virtual void bind(const Box& observation, const Box& action, uint64_t seed) = 0;
  virtual void act(uint32_t batch, const double* obs, bool explore, double* action) = 0;
  virtual void observe(const double* obs, const double* action, double reward,
                       const double* next_obs, bool terminated) = 0;
  virtual void episode_start() {}
  virtual hlr_policy_stats update(uint32_t n) = 0;
  virtual std::vector<uint8_t> save(uint32_t flags) const = 0;
  virtual void load(const uint8_t* data, uint64_t size) = 0;
};

struct Explanation {
  std::vector<uint32_t> indices;
  std::string formula;
};

// The argument checks every planner makes: a batch of predicates is truth values (NaN is a
// numeric error), an option index is in range.
inline void check_truth_values(const double* preds, uint32_t batch, uint32_t inputs) {
  const size_t n = static_cast<size_t>(batch) * inputs;
  for (size_t i = 0; i < n; ++i)
    if (!(preds[i] >= 0.0 && preds[i] <= 1.0))
      throw Error(std::isfinite(preds[i]) ? HLR_ERR_INVALID_ARGUMENT : HLR_ERR_NUMERIC,
                  "preds[" + std::to_string(i / inputs) + "][" + std::to_string(i % inputs) + "] = " +
                      std::to_string(preds[i]) + " is not a truth value in [0, 1]");
}
inline void check_option(uint32_t option, uint32_t options) {
  if (option >= options)
    throw Error(HLR_ERR_INVALID_ARGUMENT,
                "option " + std::to_string(option) + " out of range (" + std::to_string(options) + " options)");
}
// The schedule of a planner without annealing: epochs change nothing, restarts are counted.
inline hlr_planner_schedule count_restarts(uint32_t event, uint32_t& restarts) {
  if (event == HLR_SCHEDULE_RESTART)
    ++restarts;
  else if (event != HLR_SCHEDULE_EPOCH)
    throw Error(HLR_ERR_INVALID_ARGUMENT, "unknown schedule event " + std::to_string(event));
  return hlr_planner_schedule{sizeof(hlr_planner_schedule), 1.0, 0.0, 0.0, restarts};
}

class Planner {
 public:
  virtual ~Planner() = default;
  virtual void bind(uint32_t inputs, uint32_t options, uint64_t seed) = 0;
  virtual hlr_planner_params params() = 0;
  virtual void forward(uint32_t batch, const double* preds, bool train, uint64_t noise_seed,
                       double* logits) = 0;
  virtual void backward(const double* dlogits) = 0;
  virtual hlr_planner_schedule schedule(uint32_t event, bool succeeded) = 0;
  virtual Explanation explain(uint32_t option) const = 0;
  virtual std::vector<uint8_t> save() const = 0;
  virtual void load(const uint8_t* data, uint64_t size) = 0;
};

}  // namespace hilorl::sdk

#endif
