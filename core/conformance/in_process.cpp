// The model checks in the host's own process (kit.hpp: run_checks_in_process).
#include "kit.hpp"

namespace hilorl::conformance {

nlohmann::json run_checks_in_process(const ComponentRecord& rec, const Options& opt) {
  static const std::vector<Check> checks = [] {
    std::vector<Check> c;
    add_model_checks(c);
    return c;
  }();
  const uint32_t kind = rec.component->kind;
  if (kind != HLR_KIND_PREDICATES && kind != HLR_KIND_POLICY && kind != HLR_KIND_PLANNER)
    throw Error(std::string(rec.component->id) + ": only predicate generators, policies and planners are checked in process " +
                "(an environment's checks run in child processes: hilorl-conformance PLUGIN.so)");
  nlohmann::json results = nlohmann::json::array();
  bool ok = true;
  for (const Check& c : checks) {
    if (c.kind != kind) continue;
    Status st = Status::Pass;
    std::string reason;
    {
      Context ctx;
      ctx.opt = opt;
      ctx.record = &rec;
      st = run_guarded(ctx, [&] { c.run(ctx); }, reason);
    }
    ok = ok && st != Status::Fail && st != Status::Crash && st != Status::Timeout;
    results.push_back({{"check", c.name}, {"status", status_name(st)}, {"reason", reason}});
  }
  return {{"ok", ok}, {"results", results}};
}

}  // namespace hilorl::conformance
