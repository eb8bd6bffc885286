// Fuzz target: the config parsers. The first byte picks the entry point:
//   even: a component's config (sdk::Config, as inside every plugin and in the host's check of
//         it) over a fixed defaults document, the rest of the input being the user's JSON;
//   odd:  the run config (resolve_run_config), the rest split at NUL bytes into the config
//         file's text and --set key=value arguments (which cannot hold a NUL).
// A rejected input must throw the runtime's own error (hilorl::Error, sdk::Error), which names
// the problem; anything else escaping (a JSON library exception, a crash) is a finding. An
// accepted config must write out as JSON and read back to the same config.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "hilorl/core/error.hpp"
#include "hilorl/core/run_config.hpp"
#include "hilorl/cpp/config.hpp"

namespace {

// Every shape a component's defaults take: scalars, a list, a nested object checked key by key,
// an empty (free-form) object.
const char* const kDefaults = R"({
  "lr": 0.001, "steps": 100, "gamma": 0.99, "name": "adam", "noise": "gaussian", "explore": true,
  "hidden": [64, 64], "schedule": {"start": 1.0, "end": 0.05, "decay": {"kind": "exp", "rate": 0.9}},
  "extra": {}
})";

enum class Noise { gaussian, ou };

void component_config(const std::string& text) {
  try {
    hilorl::sdk::Config c(text, kDefaults, "fuzz.component");
    const std::string out = c.json_value().dump();
    hilorl::sdk::Config again(out, kDefaults, "fuzz.component");
    if (again.json_value() != c.json_value()) std::abort();
    // The typed accessors report a wrong type as an error naming the key.
    (void)c.get<double>("lr");
    (void)c.get<uint32_t>("steps");
    (void)c.get<std::vector<int>>("hidden");
    (void)c.choice<Noise>("noise", {{"gaussian", Noise::gaussian}, {"ou", Noise::ou}});
  } catch (const hilorl::sdk::Error&) {
  }
}

void run_config(const std::string& text) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (size_t nul; (nul = text.find('\0', start)) != std::string::npos; start = nul + 1)
    parts.push_back(text.substr(start, nul - start));
  parts.push_back(text.substr(start));
  const std::string file = parts[0];
  const std::vector<std::string> sets(parts.begin() + 1, parts.end());
  try {
    const hilorl::json cfg = hilorl::resolve_run_config("", file, sets, "fuzz.json");
    // What a run directory's config.json holds, and what reading it back gives.
    const std::string written = cfg.dump(2);
    if (hilorl::complete_run_config(hilorl::parse_config(written, "config.json"), "config.json") != cfg) std::abort();
  } catch (const hilorl::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] % 2 == 0)
    component_config(text);
  else
    run_config(text);
  return 0;
}
