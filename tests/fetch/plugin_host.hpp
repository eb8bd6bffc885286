// A minimal host for the tests: dlopen a plugin, find a component, create instances through the
// C ABI exactly as the runtime would.
#pragma once

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hilorl/plugin.h"

namespace fetch_test {

class Library {
 public:
  explicit Library(const std::string& path) {
    handle_ = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle_) throw std::runtime_error("dlopen " + path + ": " + dlerror());
    entry_ = static_cast<const hlr_plugin*>(dlsym(handle_, HLR_PLUGIN_ENTRY_SYMBOL));
    if (!entry_) throw std::runtime_error(path + ": no " HLR_PLUGIN_ENTRY_SYMBOL);
  }
  ~Library() {
    if (handle_) dlclose(handle_);
  }
  const hlr_component& component(const std::string& id) const {
    for (uint32_t i = 0; i < entry_->component_count; ++i)
      if (id == entry_->components[i].id) return entry_->components[i];
    throw std::runtime_error("no component " + id);
  }
  // Create an instance; on failure returns nullptr and fills `error`.
  void* create(const std::string& id, const std::string& config, std::string* error = nullptr) const {
    const hlr_component& c = component(id);
    void* self = nullptr;
    char buf[1024] = {0};
    hlr_status st = c.create(config.c_str(), nullptr, &self, buf, sizeof buf);
    if (error) *error = buf;
    return st == HLR_OK ? self : nullptr;
  }

 private:
  void* handle_ = nullptr;
  const hlr_plugin* entry_ = nullptr;
};

// An environment instance with convenience wrappers (statuses checked by the caller).
struct Env {
  const hlr_env_api* api = nullptr;
  void* self = nullptr;
  hlr_env_spec spec{};
  std::vector<double> obs, metrics_buf;

  Env(const Library& lib, const std::string& id, const std::string& config = "{}") {
    std::string err;
    self = lib.create(id, config, &err);
    if (!self) throw std::runtime_error("create " + id + ": " + err);
    api = static_cast<const hlr_env_api*>(lib.component(id).api);
    spec.struct_size = sizeof spec;
    if (api->get_spec(self, &spec) != HLR_OK) throw std::runtime_error("get_spec failed");
    obs.resize(spec.observation.dim);
    metrics_buf.resize(spec.metric_count);
  }
  ~Env() {
    if (self) api->destroy(self);
  }
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

  hlr_status reset(uint64_t seed) { return api->reset(self, seed, obs.data()); }
  hlr_status skill_reset(uint32_t skill, uint64_t seed) { return api->skill_reset(self, skill, seed, obs.data()); }
  hlr_status step(const double* action, hlr_step_result* r) {
    r->struct_size = sizeof *r;
    return api->step(self, action, obs.data(), r);
  }
  double metric(const std::string& name) {
    if (api->metrics(self, metrics_buf.data()) != HLR_OK) throw std::runtime_error(api->last_error(self));
    for (uint32_t i = 0; i < spec.metric_count; ++i)
      if (name == spec.metric_names[i]) return metrics_buf[i];
    throw std::runtime_error("no metric " + name);
  }
  uint32_t feature(const std::string& name) const {
    for (uint32_t i = 0; i < spec.observation.dim; ++i)
      if (name == spec.observation.names[i]) return i;
    throw std::runtime_error("no feature " + name);
  }
  std::vector<uint8_t> save() {
    uint64_t size = 0;
    EXPECT_EQ(api->save_state(self, nullptr, 0, &size), HLR_ERR_BUFFER_TOO_SMALL);
    std::vector<uint8_t> blob(size);
    EXPECT_EQ(api->save_state(self, blob.data(), blob.size(), &size), HLR_OK) << api->last_error(self);
    return blob;
  }
  std::string error() const { return api->last_error(self); }
};

// A policy instance bound to an env's spaces.
struct Policy {
  const hlr_policy_api* api = nullptr;
  void* self = nullptr;
  Policy(const Library& lib, const std::string& id, const hlr_env_spec& spec, const std::string& config = "{}") {
    std::string err;
    self = lib.create(id, config, &err);
    if (!self) throw std::runtime_error("create " + id + ": " + err);
    api = static_cast<const hlr_policy_api*>(lib.component(id).api);
    if (api->bind(self, &spec.observation, &spec.action, 1) != HLR_OK)
      throw std::runtime_error(std::string("bind: ") + api->last_error(self));
  }
  ~Policy() {
    if (self) api->destroy(self);
  }
  Policy(const Policy&) = delete;
  Policy& operator=(const Policy&) = delete;
  void act(const double* obs, double* action) {
    if (api->act(self, 1, obs, 0, action) != HLR_OK) throw std::runtime_error(api->last_error(self));
  }
};

}  // namespace fetch_test
