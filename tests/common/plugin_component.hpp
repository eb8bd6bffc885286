// Test helper: a component of a built plugin file, loaded by the core's registry exactly as the
// runtime loads it. Tests drive it through the core's handles (hilorl/core/components.hpp), and
// through the handle's C table (api(), self()) where they check the table's own statuses.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "hilorl/core/components.hpp"
#include "hilorl/core/registry.hpp"

namespace hilorl_test {

// The component `id` of the plugin file `path`; the file stays loaded for the whole test binary.
inline const hilorl::ComponentRecord& component(const std::string& path, const std::string& id) {
  static std::map<std::string, std::unique_ptr<hilorl::Registry>> registries;
  std::unique_ptr<hilorl::Registry>& registry = registries[path];
  if (!registry) {
    registry = std::make_unique<hilorl::Registry>();
    registry->load_file(path);
  }
  const hilorl::ComponentRecord* rec = registry->find(id);
  if (!rec) throw hilorl::Error(path + " has no component " + id);
  return *rec;
}

// The plugin's message about the last failed call on `handle`.
template <class Api>
std::string last_error(const hilorl::Handle<Api>& handle) {
  return handle.api()->last_error(handle.self());
}

// An instance of a component over its bare C table: created (the config checked against the
// component's defaults first, as the runtime does), nothing else called yet.
template <class Api>
struct Instance : hilorl::Handle<Api> {
  Instance(const hilorl::ComponentRecord& rec, const std::string& config)
      : hilorl::Handle<Api>(rec, config, hilorl::default_host()) {}
  std::string last_error() const { return hilorl_test::last_error(*this); }
};

// Why creating the component with `config` fails: its status and message (HLR_OK and "" when it
// is created).
struct CreateFailure {
  hlr_status status = HLR_OK;
  std::string message;
};
template <class Api>
CreateFailure create_failure(const hilorl::ComponentRecord& rec, const std::string& config) {
  try {
    Instance<Api> created(rec, config);
    return {};
  } catch (const hilorl::Error& e) {
    return {e.status, e.what()};
  }
}

}  // namespace hilorl_test
