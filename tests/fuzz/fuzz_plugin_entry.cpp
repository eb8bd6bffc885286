// Fuzz target: the checks the plugin loader makes on a plugin's descriptor (check_plugin_entry,
// what PluginLibrary::open runs right after dlsym), on an hlr_plugin built in memory from the
// input: struct sizes, ABI version, missing tables and functions, ids, names, descriptions and
// default configs. Sizes and versions are XORed with the valid values, so that an input of
// zeros is a valid descriptor. An accepted descriptor then goes where the host takes it: the
// `hilorl plugins` listing and the check of each component's default config. A rejection must
// throw hilorl::Error; anything else is a finding.
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fuzz_input.hpp"
#include "hilorl/abi.h"
#include "hilorl/core/components.hpp"
#include "hilorl/core/error.hpp"
#include "hilorl/core/registry.hpp"

namespace {

hlr_status fake_create(const char*, const hlr_host*, void** self, char*, uint32_t) {
  *self = nullptr;
  return HLR_ERR_UNSUPPORTED;
}
const int kFakeApi = 0;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hilorl::fuzz::Input in(data, size);
  std::deque<std::string> strings;  // stable addresses for the descriptor's C strings
  auto text = [&](size_t max, bool null) -> const char* {
    strings.push_back(in.string(max));
    return null ? nullptr : strings.back().c_str();
  };
  hlr_plugin entry{};
  const auto flags = in.take<uint8_t>();
  entry.struct_size = in.take<uint32_t>() ^ static_cast<uint32_t>(sizeof(hlr_plugin));
  entry.abi = HLR_ABI_VERSION_INIT;
  entry.abi.major ^= in.take<uint8_t>();
  entry.abi.minor = in.take<uint8_t>();
  entry.abi.patch = in.take<uint8_t>();
  entry.name = text(32, flags & 1);
  entry.version = text(16, flags & 2);
  std::vector<hlr_component> components(in.take<uint8_t>() % 9);
  for (auto& c : components) {
    const auto cflags = in.take<uint8_t>();
    c.struct_size = in.take<uint32_t>() ^ static_cast<uint32_t>(sizeof(hlr_component));
    c.kind = in.take<uint8_t>() % 6;
    c.id = text(24, cflags & 1);
    c.description = text(48, cflags & 2);
    c.default_config_json = text(200, cflags & 4);
    c.create = cflags & 8 ? nullptr : &fake_create;
    c.api = cflags & 16 ? nullptr : &kFakeApi;
  }
  entry.component_count = static_cast<uint32_t>(components.size());
  static const hlr_component kNone{};  // a plugin without components still has a table pointer
  entry.components = flags & 4 ? nullptr : components.empty() ? &kNone : components.data();
  std::vector<const char*> docs(components.size());
  for (auto& d : docs) d = text(120, in.take<uint8_t>() & 1);
  entry.config_docs = flags & 8 ? docs.data() : nullptr;
  try {
    hilorl::check_plugin_entry(entry, "fuzz.so");
  } catch (const hilorl::Error&) {
    return 0;
  }
  for (uint32_t i = 0; i < entry.component_count; ++i) {
    const hlr_component& c = entry.components[i];
    (void)hilorl::component_listing(entry, c, "fuzz.so").dump(2);
    try {
      (void)hilorl::resolve_config(c, "{}");
    } catch (const hilorl::Error&) {
    }
  }
  return 0;
}
