// Test helper: dlopen a plugin module and find one of its components by id.
#pragma once
#include <dlfcn.h>

#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "hilorl/plugin.h"

namespace hilorl_test {

struct Plugin {
  void* handle = nullptr;
  const hlr_plugin* entry = nullptr;
  explicit Plugin(const std::string& path) {
    handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) throw std::runtime_error("dlopen " + path + ": " + dlerror());
    entry = static_cast<const hlr_plugin*>(dlsym(handle, HLR_PLUGIN_ENTRY_SYMBOL));
    if (!entry) throw std::runtime_error(path + ": no " HLR_PLUGIN_ENTRY_SYMBOL);
  }
  ~Plugin() {
    if (handle) dlclose(handle);
  }
  Plugin(const Plugin&) = delete;
  Plugin& operator=(const Plugin&) = delete;
  const hlr_component& component(const std::string& id) const {
    for (uint32_t i = 0; i < entry->component_count; ++i)
      if (id == entry->components[i].id) return entry->components[i];
    throw std::runtime_error("no component " + id);
  }
};

// The component `id` of the plugin file `path`, which stays loaded for the whole test binary.
inline const hlr_component& loaded_component(const std::string& path, const std::string& id) {
  static std::map<std::string, std::unique_ptr<Plugin>> plugins;
  std::unique_ptr<Plugin>& p = plugins[path];
  if (!p) p = std::make_unique<Plugin>(path);
  return p->component(id);
}

// Create an instance; on failure return NULL and put the message into *error.
inline void* create(const hlr_component& c, const std::string& config, std::string* error = nullptr) {
  void* self = nullptr;
  char buf[1024] = {0};
  hlr_status st = c.create(config.c_str(), nullptr, &self, buf, sizeof(buf));
  if (error) *error = buf;
  return st == HLR_OK ? self : nullptr;
}

// A planner instance through the ABI, with the two-call idioms done once.
struct PlannerHandle {
  const hlr_planner_api* api;
  std::string error;  // before self: create() writes it
  void* self = nullptr;
  PlannerHandle(const hlr_component& c, const std::string& cfg)
      : api(static_cast<const hlr_planner_api*>(c.api)), self(create(c, cfg, &error)) {}
  ~PlannerHandle() {
    if (self) api->destroy(self);
  }
  PlannerHandle(const PlannerHandle&) = delete;
  PlannerHandle& operator=(const PlannerHandle&) = delete;
  std::string last() const { return api->last_error(self); }
  hlr_planner_params params() const {
    hlr_planner_params p{};
    p.struct_size = sizeof(p);
    EXPECT_EQ(api->params(self, &p), HLR_OK);
    return p;
  }
  std::vector<uint8_t> save() const {
    uint64_t size = 0;
    EXPECT_EQ(api->save(self, nullptr, 0, &size), HLR_ERR_BUFFER_TOO_SMALL);
    std::vector<uint8_t> b(size);
    EXPECT_EQ(api->save(self, b.data(), b.size(), &size), HLR_OK);
    return b;
  }
  // explain: indices and formula through the two-call idiom.
  std::pair<std::vector<uint32_t>, std::string> explain(uint32_t option) const {
    uint32_t count = 0;
    uint64_t fsize = 0;
    api->explain(self, option, nullptr, 0, &count, nullptr, 0, &fsize);
    std::vector<uint32_t> idx(count);
    std::string f(fsize, '\0');
    EXPECT_EQ(api->explain(self, option, idx.data(), count, &count, f.data(), fsize, &fsize), HLR_OK) << last();
    f.resize(fsize - 1);
    return {idx, f};
  }
};

}  // namespace hilorl_test
