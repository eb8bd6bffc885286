// Test harness: dlopen a plugin .so, create components through the C ABI, run episodes.
#ifndef HILORL_TESTS_DDPG_HARNESS_HPP
#define HILORL_TESTS_DDPG_HARNESS_HPP

#include <dlfcn.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "hilorl/plugin.h"

namespace harness {

struct Library {
  void* handle = nullptr;
  const hlr_plugin* entry = nullptr;
  explicit Library(const char* path) {
    handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!handle) throw std::runtime_error(std::string("dlopen ") + path + ": " + dlerror());
    entry = static_cast<const hlr_plugin*>(dlsym(handle, HLR_PLUGIN_ENTRY_SYMBOL));
    if (!entry) throw std::runtime_error(std::string(path) + ": no hlr_plugin_entry");
  }
  ~Library() {
    if (handle) dlclose(handle);
  }
  const hlr_component& component(const std::string& id) const {
    for (uint32_t i = 0; i < entry->component_count; ++i)
      if (id == entry->components[i].id) return entry->components[i];
    throw std::runtime_error("no component " + id);
  }
};

inline const hlr_host* host() {
  static const hlr_host h{sizeof(hlr_host), HLR_ABI_VERSION_INIT, nullptr, nullptr};
  return &h;
}

// Create an instance; on failure return the status and leave the message in `error`.
inline hlr_status create(const hlr_component& c, const std::string& cfg, void** self, std::string* error = nullptr) {
  char buf[1024] = {0};
  hlr_status s = c.create(cfg.c_str(), host(), self, buf, sizeof(buf));
  if (error) *error = buf;
  return s;
}

struct Env {
  const hlr_env_api* api = nullptr;
  void* self = nullptr;
  hlr_env_spec spec{};
  Env(const Library& lib, const std::string& id, const std::string& cfg = "{}") {
    const hlr_component& c = lib.component(id);
    std::string err;
    if (create(c, cfg, &self, &err) != HLR_OK) throw std::runtime_error(id + ": " + err);
    api = static_cast<const hlr_env_api*>(c.api);
    spec.struct_size = sizeof(spec);
    api->get_spec(self, &spec);
  }
  ~Env() { api->destroy(self); }
  uint32_t obs_dim() const { return spec.observation.dim; }
  uint32_t act_dim() const { return spec.action.dim; }
};

struct Policy {
  const hlr_policy_api* api = nullptr;
  void* self = nullptr;
  Policy(const Library& lib, const std::string& cfg) {
    const hlr_component& c = lib.component("policy.ddpg");
    std::string err;
    if (create(c, cfg, &self, &err) != HLR_OK) throw std::runtime_error("policy.ddpg: " + err);
    api = static_cast<const hlr_policy_api*>(c.api);
  }
  ~Policy() { api->destroy(self); }
  hlr_status bind(const Env& env, uint64_t seed) {
    return api->bind(self, &env.spec.observation, &env.spec.action, seed);
  }
  std::vector<uint8_t> save(uint32_t flags = 0) {
    uint64_t n = 0;
    if (api->save(self, flags, nullptr, 0, &n) != HLR_ERR_BUFFER_TOO_SMALL) throw std::runtime_error("save size");
    std::vector<uint8_t> b(n);
    if (api->save(self, flags, b.data(), n, &n) != HLR_OK) throw std::runtime_error(api->last_error(self));
    return b;
  }
  hlr_status load(const std::vector<uint8_t>& b) { return api->load(self, b.data(), b.size()); }
  std::string error() { return api->last_error(self); }
};

// Train for `steps` env steps, one update per step (SB3's train_freq 1, gradient_steps 1).
inline void train(Env& env, Policy& pol, uint64_t steps, uint64_t seed) {
  std::vector<double> obs(env.obs_dim()), next(env.obs_dim()), act(env.act_dim());
  bool running = false;
  hlr_step_result res{sizeof(hlr_step_result), 0, 0, 0};
  for (uint64_t t = 0; t < steps; ++t) {
    if (!running) {
      if (env.api->reset(env.self, seed++, obs.data()) != HLR_OK) throw std::runtime_error("reset");
      pol.api->episode_start(pol.self);
      running = true;
    }
    if (pol.api->act(pol.self, 1, obs.data(), 1, act.data()) != HLR_OK) throw std::runtime_error(pol.error());
    if (env.api->step(env.self, act.data(), next.data(), &res) != HLR_OK) throw std::runtime_error("step");
    if (pol.api->observe(pol.self, obs.data(), act.data(), res.reward, next.data(), res.terminated) != HLR_OK)
      throw std::runtime_error(pol.error());
    hlr_policy_stats st{};
    if (pol.api->update(pol.self, 1, &st) != HLR_OK) throw std::runtime_error(pol.error());
    obs = next;
    running = !(res.terminated || res.truncated);
  }
}

struct Eval {
  double mean_return = 0, success = 0;
};

// Deterministic episodes (explore = 0) from seeds base, base + 1, ...
inline Eval evaluate(Env& env, Policy& pol, int episodes, uint64_t base, uint32_t success_metric = UINT32_MAX) {
  std::vector<double> obs(env.obs_dim()), act(env.act_dim()), metrics(env.spec.metric_count + 1);
  Eval e;
  hlr_step_result res{sizeof(hlr_step_result), 0, 0, 0};
  for (int k = 0; k < episodes; ++k) {
    env.api->reset(env.self, base + k, obs.data());
    double ret = 0;
    do {
      pol.api->act(pol.self, 1, obs.data(), 0, act.data());
      env.api->step(env.self, act.data(), obs.data(), &res);
      ret += res.reward;
    } while (!res.terminated && !res.truncated);
    e.mean_return += ret / episodes;
    if (success_metric != UINT32_MAX) {
      env.api->metrics(env.self, metrics.data());
      e.success += metrics[success_metric] / episodes;
    }
  }
  return e;
}

}  // namespace harness

#endif
