// Test helper: dlopen a plugin module and find one of its components by id.
#pragma once
#include <dlfcn.h>

#include <stdexcept>
#include <string>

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

// Create an instance; on failure return NULL and put the message into *error.
inline void* create(const hlr_component& c, const std::string& config, std::string* error = nullptr) {
  void* self = nullptr;
  char buf[1024] = {0};
  hlr_status st = c.create(config.c_str(), nullptr, &self, buf, sizeof(buf));
  if (error) *error = buf;
  return st == HLR_OK ? self : nullptr;
}

}  // namespace hilorl_test
