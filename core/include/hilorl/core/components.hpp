// RAII wrappers over the component tables of the C ABI. Every failing call throws hilorl::Error
// with the component id, the call and the plugin's own message; every call is recorded for the
// crash and hang reports (plugin_calls.hpp); what a call returns is checked (finite, in bounds)
// unless the checks are off.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hilorl/abi.h"
#include "hilorl/core/error.hpp"
#include "hilorl/core/plugin_calls.hpp"
#include "hilorl/core/registry.hpp"

namespace hilorl {

// Resolve a user config (JSON text, "" = defaults) against the component's defaults: invalid JSON
// and unknown keys are errors naming the component and key. Returns the full resolved config.
std::string resolve_config(const hlr_component& c, const std::string& user_json);

template <class Api>
class Handle {
 public:
  Handle(const ComponentRecord& rec, const std::string& config_json, const hlr_host* host);
  ~Handle() {
    if (self_) {
      PluginCall in(id_.c_str(), "destroy");
      api_->destroy(self_);
    }
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  const std::string& id() const { return id_; }
  const std::string& config() const { return config_; }
  void* self() const { return self_; }
  const Api* api() const { return api_; }

 protected:
  // Run one call of the plugin's table (a lambda returning its status), recorded as `what`.
  template <class F>
  void call(const char* what, F&& fn) const {
    hlr_status st;
    {
      PluginCall in(id_.c_str(), what);
      st = fn();
    }
    if (st != HLR_OK) fail(st, what);
  }
  [[noreturn]] void fail(hlr_status st, const char* what) const;
  // A plugin output that breaks the contract: an error naming the component, the call, the
  // episode and step this thread is in, and what is wrong.
  [[noreturn]] void bad_output(const char* what, const std::string& detail, hlr_status st = HLR_ERR_NUMERIC) const;
  // Two-call idiom for byte blobs.
  template <class F>
  std::vector<uint8_t> read_blob(const char* what, F&& blob) const {
    uint64_t size = 0;
    hlr_status st;
    {
      PluginCall in(id_.c_str(), what);
      st = blob(nullptr, 0, &size);
    }
    if (st != HLR_OK && st != HLR_ERR_BUFFER_TOO_SMALL) fail(st, what);
    std::vector<uint8_t> out(size);
    call(what, [&] { return blob(out.data(), size, &size); });
    out.resize(size);
    return out;
  }

  const Api* api_;
  void* self_ = nullptr;
  std::string id_;
  std::string config_;
  std::shared_ptr<PluginLibrary> library_;  // keeps the code loaded while the instance lives
};

// A predicate generator and its config for the task (the environment's predicate hints).
struct PredicateHint {
  std::string component, config_json;
};

// An environment's optional capabilities, read once at creation: from its extensions
// (hilorl/ext/env.h) when the plugin has get_extension (ABI 1.2), otherwise from the ABI 1.1 spec
// flags, skill fields and table slots. The function pointers are the plugin's own; NULL = absent.
struct EnvCapabilities {
  bool extensions = false;  // read through get_extension
  std::vector<std::string> skill_names, skill_descriptions;
  hlr_status (*skill_reset)(void*, uint32_t, uint64_t, double*) = nullptr;
  hlr_status (*skill_status)(void*, uint32_t, double*, uint32_t*) = nullptr;
  hlr_status (*skill_available)(void*, uint32_t*) = nullptr;
  hlr_status (*save_state)(void*, uint8_t*, uint64_t, uint64_t*) = nullptr;
  hlr_status (*restore_state)(void*, const uint8_t*, uint64_t) = nullptr;
  hlr_status (*render_svg)(void*, char*, uint64_t, uint64_t*) = nullptr;
  std::vector<PredicateHint> predicate_hints;
  // What each observation feature / action element means ("" = undocumented; empty: none at all).
  std::vector<std::string> observation_docs, action_docs;
};

class Environment : public Handle<hlr_env_api> {
 public:
  Environment(const ComponentRecord& rec, const std::string& config_json, const hlr_host* host);
  // The spec without its ABI 1.1 capability fields (flags, skills, default predicates: cleared, so
  // that they are read only through the accessors below, whatever ABI the plugin was built for).
  const hlr_env_spec& spec() const { return spec_; }
  const EnvCapabilities& capabilities() const { return caps_; }
  uint32_t obs_dim() const { return spec_.observation.dim; }
  uint32_t act_dim() const { return spec_.action.dim; }
  std::vector<std::string> metric_names() const;
  uint32_t skill_count() const { return static_cast<uint32_t>(caps_.skill_names.size()); }
  const std::vector<std::string>& skill_names() const { return caps_.skill_names; }
  const std::vector<PredicateHint>& predicate_hints() const { return caps_.predicate_hints; }
  // The hinted config of predicate generator `component`, or nullptr.
  const std::string* predicate_hint(const std::string& component) const;
  void reset(uint64_t seed, double* obs);
  hlr_step_result step(const double* action, double* obs);
  void metrics(double* out) {
    call("metrics", [&] { return api_->metrics(self_, out); });
  }
  void skill_reset(uint32_t skill, uint64_t seed, double* obs);
  void skill_status(uint32_t skill, double* reward, uint32_t* done);
  // The skills that may start now (the initiation sets): skill_count entries of 0 / 1, at least
  // one 1; all 1 when the environment declares none.
  void skill_available(uint32_t* out);
  bool has_initiation() const { return caps_.skill_available != nullptr; }
  bool can_save() const { return caps_.save_state != nullptr; }
  bool can_render() const { return caps_.render_svg != nullptr; }
  std::vector<uint8_t> save_state() const;
  void restore_state(const std::vector<uint8_t>& blob);
  std::string render_svg() const;

 private:
  void check_observation(const char* what, const double* obs) const;
  void read_extensions();
  void read_abi_1_1();
  void add_skill(uint32_t k, const hlr_skill_info& info);
  hlr_env_spec spec_{};
  EnvCapabilities caps_;
};

class PredicateGenerator : public Handle<hlr_predicates_api> {
 public:
  PredicateGenerator(const ComponentRecord& rec, const std::string& config_json, const hlr_host* host,
                     const hlr_box& observation);
  uint32_t count() const { return count_; }
  hlr_predicate_info describe(uint32_t i) const;
  void evaluate(uint32_t batch, const double* obs, double* out);

 private:
  uint32_t count_ = 0, obs_dim_ = 0;
};

class Policy : public Handle<hlr_policy_api> {
 public:
  Policy(const ComponentRecord& rec, const std::string& config_json, const hlr_host* host,
         const hlr_box& observation, const hlr_box& action, uint64_t seed);
  void act(uint32_t batch, const double* obs, bool explore, double* action);
  void observe(const double* obs, const double* action, double reward, const double* next_obs, bool terminated) {
    call("observe", [&] { return api_->observe(self_, obs, action, reward, next_obs, terminated ? 1u : 0u); });
  }
  void episode_start() {
    if (api_->episode_start) call("episode_start", [&] { return api_->episode_start(self_); });
  }
  hlr_policy_stats update(uint32_t n);
  std::vector<uint8_t> save(uint32_t flags) const;
  void load(const std::vector<uint8_t>& blob);

 private:
  uint32_t act_dim_ = 0;
};

struct PlannerExplanation {
  std::vector<uint32_t> indices;
  std::string formula;  // inputs appear as p<i>
};

class Planner : public Handle<hlr_planner_api> {
 public:
  Planner(const ComponentRecord& rec, const std::string& config_json, const hlr_host* host,
          uint32_t inputs, uint32_t options, uint64_t seed);
  uint32_t inputs() const { return inputs_; }
  uint32_t options() const { return options_; }
  hlr_planner_params params();
  void forward(uint32_t batch, const double* preds, bool train, uint64_t noise_seed, double* logits);
  void backward(const double* dlogits) {
    call("backward", [&] { return api_->backward(self_, dlogits); });
  }
  hlr_planner_schedule schedule(uint32_t event, bool succeeded);
  PlannerExplanation explain(uint32_t option) const;
  std::vector<uint8_t> save() const;
  void load(const std::vector<uint8_t>& blob);

 private:
  uint32_t inputs_, options_;
};

}  // namespace hilorl
