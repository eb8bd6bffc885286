// Plugin loading and the component registry.
//
// Plugins are loaded with dlopen(RTLD_NOW | RTLD_LOCAL) from explicit paths and from the plugin
// search path: HILORL_PLUGIN_PATH (':'-separated folders or files), then the plugin folder next to
// the running binary (install and build trees share the layout bin/ + lib/hilorl/plugins/). The
// current directory is never searched implicitly. A bad file on the search path is skipped with a
// warning; a bad explicit path is an error.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hilorl/abi.h"

namespace hilorl {

// The checks made on a plugin's hlr_plugin_entry before anything else of it is used (and before
// its init runs): the ABI major version, the struct size, the component table, each component's
// id, create function and api table, no id twice. Errors name `path`. Separate from open() so
// that a descriptor can be checked without a library (the tests and the fuzzer build them in
// memory).
void check_plugin_entry(const hlr_plugin& entry, const std::string& path);

// One loaded plugin library; unloads on destruction (after every instance made from it is gone,
// which the shared_ptr held by each instance guarantees).
class PluginLibrary {
 public:
  static std::shared_ptr<PluginLibrary> open(const std::string& path, const hlr_host* host);
  // A plugin whose entry is already in this process (a host registering components it defines
  // itself, e.g. Python classes): the same checks and init as a loaded file, no dlopen. `name`
  // stands for the path in listings and errors ("in-process:<name>"); `owner` keeps the entry and
  // whatever its functions use alive until the library is gone.
  static std::shared_ptr<PluginLibrary> in_process(const hlr_plugin& entry, const std::string& name,
                                                   const hlr_host* host, std::shared_ptr<void> owner);
  ~PluginLibrary();
  PluginLibrary(const PluginLibrary&) = delete;
  PluginLibrary& operator=(const PluginLibrary&) = delete;

  const std::string& path() const { return path_; }
  const hlr_plugin& entry() const { return *entry_; }
  std::string abi_version() const;

 private:
  PluginLibrary() = default;
  std::string path_;
  void* handle_ = nullptr;
  const hlr_plugin* entry_ = nullptr;
  std::shared_ptr<void> owner_;
};

struct ComponentRecord {
  const hlr_component* component;
  std::shared_ptr<PluginLibrary> library;
  std::string kind_name() const;
};

const char* kind_name(uint32_t kind);
// What `hilorl plugins` lists of a component of the plugin `entry` loaded from `file`: kind, id,
// description, file, plugin name and version, ABI version.
nlohmann::json component_listing(const hlr_plugin& entry, const hlr_component& c, const std::string& file);

// The keys of a config object with their values: key paths ("a.b" for a key of a nested object;
// an empty object is a key itself, a free-form config), in the object's order.
std::vector<std::pair<std::string, nlohmann::json>> config_keys(const nlohmann::json& config);
// The smallest entry a plugin may export: ABI 1.0 / 1.1's hlr_plugin, which ends with the
// component table; the fields appended since are read only when struct_size covers them.
inline constexpr size_t kPluginEntryMinSize = offsetof(hlr_plugin, config_docs);

// What the config keys of the entry's component `component` mean (ABI 1.2), or nullptr.
const char* config_docs(const hlr_plugin& entry, uint32_t component);

// The host's service table: logging to stderr at or above a level.
const hlr_host* default_host();
// The host's config service, hilorl.host.config/1 (host_config.cpp).
const hlr_host_config* host_config_service();
void set_log_level(uint32_t level);

// A file or folder of the search path that was not loaded, and why.
struct SkippedPlugin {
  std::string path, reason;
};

class Registry {
 public:
  explicit Registry(const hlr_host* host = default_host()) : host_(host) {}

  // Load one plugin file. Errors: file not found, not a plugin, ABI major mismatch, duplicate id.
  void load_file(const std::string& path);
  // Register an in-process plugin (PluginLibrary::in_process): its components are then found,
  // created and checked exactly like those of a loaded file. Errors: as load_file's.
  void add_in_process(const hlr_plugin& entry, const std::string& name, std::shared_ptr<void> owner = nullptr);
  // Every *.so in a folder (sorted by name), or a single file.
  void load_path(const std::string& path);
  // HILORL_PLUGIN_PATH, then the default plugin folder of the running binary. A file there that
  // does not load (not a plugin, another ABI, a duplicate id) and a folder that does not exist
  // are skipped with a warning and recorded in skipped(); the rest loads. (An explicit
  // load_file / load_path stays an error.)
  void load_search_path();
  const std::vector<SkippedPlugin>& skipped() const { return skipped_; }
  // The folders searched by load_search_path(), in order.
  static std::vector<std::string> search_path();

  const std::vector<ComponentRecord>& components() const { return components_; }
  const ComponentRecord* find(const std::string& id) const;
  // Like find(), but an unknown id is an error that lists the ids of that kind.
  const ComponentRecord& get(const std::string& id, uint32_t kind) const;
  std::vector<std::string> ids(uint32_t kind) const;
  const hlr_host* host() const { return host_; }

 private:
  const hlr_host* host_;
  std::vector<std::shared_ptr<PluginLibrary>> libraries_;
  std::vector<ComponentRecord> components_;
  std::vector<SkippedPlugin> skipped_;
  void skip(const std::string& path, const std::string& reason);
  void add_library(std::shared_ptr<PluginLibrary> lib);
};

}  // namespace hilorl
