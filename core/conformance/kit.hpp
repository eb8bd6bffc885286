// hilorl-conformance: shared declarations of the checks and the context they run in.
//
// A check is a function that runs inside its own child process. It returns normally to pass,
// or throws Outcome (fail / skip / warn) with a reason; any other exception is a failure too.
// Crashes and hangs are seen by the parent from outside.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hilorl/abi.h"
#include "hilorl/core/components.hpp"
#include "hilorl/core/registry.hpp"
#include "hilorl/core/rng.hpp"

namespace hilorl::conformance {

enum class Status { Pass, Fail, Crash, Timeout, Skip, Warn };
const char* status_name(Status s);

// Thrown by a check to end with something other than a pass.
struct Outcome {
  Status status;
  std::string reason;
};
[[noreturn]] void fail(const std::string& why);
[[noreturn]] void skip(const std::string& why);
// A pass that carries a caveat: thrown at the end of a check, so the check's work is done.
[[noreturn]] void warn(const std::string& why);
inline void expect(bool ok, const std::string& why) {
  if (!ok) fail(why);
}

struct Context;
// Runs `body` (a check and its set-up) and returns how it ended: a pass (reason: the context's
// note), the Outcome it threw, or a failure for any other exception (reason: its message).
Status run_guarded(Context& ctx, const std::function<void()>& body, std::string& reason);

// The options of a run, as the child sees them.
struct Options {
  std::string plugin;          // the plugin file under test
  std::string component;       // "" = every component
  uint64_t seed = 0;
  std::string config = "{}";   // config of the tested component
  std::string env;             // environment supplying an observation space ("" = automatic)
  std::string env_config = "{}";
  uint32_t max_steps = 400;    // cap on steps per episode in the checks (the step-limit check may run longer)
};

// What a check of one component works with. Created in the child.
struct Context {
  Options opt;
  std::unique_ptr<Registry> registry;  // the plugin under test only
  const ComponentRecord* record = nullptr;  // the component (NULL for library checks)
  std::string note;  // the reason shown with a pass (what context was used, what was measured)

  const hlr_component& component() const { return *record->component; }
  std::string id() const { return record ? record->component->id : "library"; }
  // A generator seeded from --seed and the check's name, so each check has its own stream.
  Rng rng(const std::string& salt) const;
  // "seed S": appended to the reasons of randomised checks for replay.
  std::string seed_note() const { return " [seed " + std::to_string(opt.seed) + "]"; }
};

struct Check {
  std::string name;
  uint32_t kind;      // HLR_KIND_* or 0 for library checks
  std::string what;   // one line: what it asserts
  std::function<void(Context&)> run;
};

// Every check, in the order they run.
const std::vector<Check>& all_checks();
void add_library_checks(std::vector<Check>& out);
void add_env_checks(std::vector<Check>& out);
void add_model_checks(std::vector<Check>& out);  // predicates, policy, planner

// The model checks (predicate generators, policies, planners) of `rec` run one after another in
// this process, for components a host registered itself (no plugin file to fork a child over): a
// crash or a hang ends the host. `opt.env` (or the plugin search path) supplies the context.
// Returns {"ok": bool, "results": [{"check", "status", "reason"}, ...]}; a component of another
// kind is an Error (its checks need child processes: hilorl-conformance).
nlohmann::json run_checks_in_process(const ComponentRecord& rec, const Options& opt);

// The dynamic symbols a shared object defines (from its ELF .dynsym). Throws on a non-ELF file.
std::vector<std::string> defined_dynamic_symbols(const std::string& path);

// ---------------------------------------------------------------- helpers shared by the checks

std::string fmt(double v);  // shortest round-trip text
bool same_bits(const std::vector<double>& a, const std::vector<double>& b);
// Index of the first element where a and b differ bit-wise, or -1.
long first_difference(const std::vector<double>& a, const std::vector<double>& b);
// A synthetic box with generic names x0..x{dim-1}.
struct OwnedBox {
  std::vector<double> low, high;
  std::vector<std::string> names;
  std::vector<const char*> ptrs;
  hlr_box view();
};
OwnedBox synthetic_box(uint32_t dim, double lo, double hi, const std::string& prefix);
OwnedBox copy_box(const hlr_box& b);
// A random point of a box (uniform for finite bounds, wide normal for infinite ones).
void sample_box(Rng& r, const hlr_box& b, double* out);
std::string status_text(hlr_status s);

// The plugin files on the plugin search path (HILORL_PLUGIN_PATH, then the default folder), in
// search order, without the tested file itself.
std::vector<std::string> search_path_plugins(const std::string& tested_plugin);

// The environments that can supply context (an observation space, default predicates): the
// tested plugin's own, then those on the plugin search path. Loaded lazily, errors ignored.
struct EnvSource {
  std::unique_ptr<Registry> registry;  // the search path, one file at a time
  std::vector<const ComponentRecord*> envs(const Context& ctx);
};

}  // namespace hilorl::conformance
