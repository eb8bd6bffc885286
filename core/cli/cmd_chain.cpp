// hilorl chain: a run's options measured from the states that reference options hand over.
//
// Along a fixed sequence of skills (the task's chain, e.g. approach,grab,reach), the reference
// options (the `options` / `policy` of a run config: the scripted phases of
// docs/experiments/fetch_*_scripted_options.json) act one after the other, each until its skill's
// done test holds; at position k the run's own option k takes over from the state the reference
// left and acts until its done (or the episode ends). Per skill: the run's option's success from
// those hand-overs and its steps, against the reference's; and the whole chain done by the run's
// options and by the reference alone (no planner: every option runs until done); and the
// reference option from the run's own hand-over (is the skill weak, or handed bad states?).
#include <algorithm>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "hilorl/core/rng.hpp"
#include "hilorl/core/seed_streams.hpp"
#include "hilorl/core/run_config.hpp"

namespace hilorl::cli {

namespace {

nlohmann::json stat_json(const std::vector<double>& xs) {
  if (xs.empty()) return nullptr;
  return summarise(xs).to_json();
}

}  // namespace

void add_chain(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand(
      "chain",
      "A run's options from the states reference options hand over: along --sequence, the reference options act "
      "each until its skill is done, then the run's option of the next skill takes over until its done; per skill "
      "its success and steps from those hand-overs, and the whole chain by the run's options and by the reference");
  auto run_dir = std::make_shared<std::string>();
  auto reference = std::make_shared<std::string>();
  auto seq = std::make_shared<std::vector<std::string>>();
  auto episodes = std::make_shared<uint32_t>(500);
  auto json_out = std::make_shared<bool>(false);
  cmd->add_option("--run", *run_dir, "Run directory (its options are measured)")->required();
  cmd->add_option("--reference", *reference,
                  "Run config (file or inline JSON) whose `policy` / `options` are the reference options, e.g. "
                  "docs/experiments/fetch_pick_place_scripted_options.json (fixed policies: nothing is trained)")
      ->required();
  cmd->add_option("--sequence", *seq, "The skills in the task's order, comma-separated (approach,grab,reach)")
      ->delimiter(',')
      ->required();
  cmd->add_option("--episodes", *episodes, "Episodes (the run's evaluation episodes, by seed)")->capture_default_str();
  cmd->add_flag("--json", *json_out, "Print JSON");
  cmd->callback([&ctx, run_dir, reference, seq, episodes, json_out] {
    auto t = Trainer::open_run(ctx.registry(), *run_dir, 1);
    Hierarchy& h = t->hierarchy();
    Worker& w = h.master();
    Environment& env = *w.env;
    const auto& names = h.option_names();
    std::vector<uint32_t> chain;
    for (const auto& s : *seq) {
      const auto it = std::find(names.begin(), names.end(), s);
      if (it == names.end()) throw Error("--sequence: " + *run_dir + " has no option '" + s + "'");
      chain.push_back(static_cast<uint32_t>(it - names.begin()));
    }
    // The reference options, built as a run under that config would build them.
    const nlohmann::json ref_cfg = resolve_run_config(t->config()["env"]["id"], json_arg(*reference, "--reference"), {});
    const hlr_env_spec& spec = env.spec();
    std::vector<std::unique_ptr<Policy>> ref;
    for (uint32_t k = 0; k < h.option_count(); ++k) {
      const OptionPolicy op = option_policy(ref_cfg, names, k);
      ref.push_back(std::make_unique<Policy>(ctx.registry().get(op.id, HLR_KIND_POLICY), op.config.dump(),
                                             ctx.registry().host(), spec.observation, spec.action,
                                             Rng::derive(ref_cfg["seed"].get<uint64_t>(), stream::kOptions + k)));
    }
    const int sm = h.success_metric();
    std::vector<double> obs(h.obs_dim()), metrics(h.metric_names().size());
    const size_t n = chain.size();
    // Per position: the run's option from the reference's hand-over (success, steps when done),
    // the reference's own steps; episodes where the reference failed before it are not counted.
    std::vector<std::vector<double>> own_ok(n), own_steps(n), ref_steps(n), ref_after_own(n), own_after_own(n);
    std::vector<double> own_chain, ref_chain;
    std::vector<uint32_t> ref_failed(n, 0);
    const uint64_t first = t->evaluation_seed();
    auto task_success = [&] {
      env.metrics(metrics.data());
      return sm >= 0 ? metrics[sm] : 0.0;
    };
    for (uint32_t e = 0; e < *episodes; ++e) {
      // The reference alone, and where it hands over.
      env.reset(first + e, obs.data());
      bool ok = true;
      for (size_t j = 0; j < n && ok; ++j) {
        const PolicyRun s = run_option(env, *ref[chain[j]], chain[j], obs);
        if (s.done) ref_steps[j].push_back(s.steps);
        ok = s.done && !(s.ended && j + 1 < n);
        if (!ok) ref_failed[j]++;
      }
      ref_chain.push_back(ok ? task_success() : 0.0);
      // The run's options alone.
      env.reset(first + e, obs.data());
      ok = true;
      for (size_t j = 0; j < n && ok; ++j) {
        const PolicyRun s = run_option(env, *w.options[chain[j]], chain[j], obs);
        ok = s.done && !(s.ended && j + 1 < n);
        own_after_own[j].push_back(ok ? 1.0 : 0.0);
      }
      own_chain.push_back(ok ? task_success() : 0.0);
      // The run's option j from the reference's hand-over (the environment replays exactly).
      for (size_t j = 0; j < n; ++j) {
        env.reset(first + e, obs.data());
        bool handed = true;
        for (size_t m = 0; m < j && handed; ++m) {
          const PolicyRun s = run_option(env, *ref[chain[m]], chain[m], obs);
          handed = s.done && !s.ended;
        }
        if (!handed) break;
        const PolicyRun s = run_option(env, *w.options[chain[j]], chain[j], obs);
        own_ok[j].push_back(s.done ? 1.0 : 0.0);
        if (s.done) own_steps[j].push_back(s.steps);
      }
      // The other way round: the reference option j from the run's own hand-over, which tells a
      // skill that fails from good states from one handed bad states.
      for (size_t j = 1; j < n; ++j) {
        env.reset(first + e, obs.data());
        bool handed = true;
        for (size_t m = 0; m < j && handed; ++m) {
          const PolicyRun s = run_option(env, *w.options[chain[m]], chain[m], obs);
          handed = s.done && !s.ended;
        }
        if (!handed) break;
        ref_after_own[j].push_back(run_option(env, *ref[chain[j]], chain[j], obs).done ? 1.0 : 0.0);
      }
    }
    nlohmann::json out = {{"run", *run_dir}, {"episodes", *episodes}, {"sequence", *seq},
                          {"chain", {{"run_options", stat_json(own_chain)}, {"reference", stat_json(ref_chain)}}},
                          {"skills", nlohmann::json::array()}};
    for (size_t j = 0; j < n; ++j)
      out["skills"].push_back({{"skill", names[chain[j]]},
                               {"handed_over", own_ok[j].size()},
                               {"success", stat_json(own_ok[j])},
                               {"steps", stat_json(own_steps[j])},
                               {"reference_steps", stat_json(ref_steps[j])},
                               {"reference_failed", ref_failed[j]},
                               {"reference_from_run_handover", stat_json(ref_after_own[j])},
                               {"run_from_run_handover", stat_json(own_after_own[j])}});
    if (*json_out) {
      std::printf("%s\n", out.dump(2).c_str());
      return;
    }
    std::printf("%s, %u episodes, chain %s\n", run_dir->c_str(), *episodes, out["sequence"].dump().c_str());
    std::printf("  %-10s %8s  %-22s %-7s %-9s  %s\n", "skill", "handed", "success [95 % CI]", "steps", "ref steps",
                "the reference from the run's hand-over; the run's option from it");
    for (size_t j = 0; j < n; ++j) {
      const MetricStat s = summarise(own_ok[j]), st = summarise(own_steps[j]), rs = summarise(ref_steps[j]);
      std::printf("  %-10s %8zu  %.3f [%.3f, %.3f]   %-7.1f %-9.1f", names[chain[j]].c_str(), own_ok[j].size(), s.mean,
                  s.low, s.high, st.mean, rs.mean);
      if (ref_after_own[j].empty()) {
        std::printf("  -\n");
      } else {
        const MetricStat r = summarise(ref_after_own[j]), o = summarise(own_after_own[j]);
        std::printf("  %.3f [%.3f, %.3f] of %zu; %.3f of %zu\n", r.mean, r.low, r.high, ref_after_own[j].size(), o.mean,
                    own_after_own[j].size());
      }
    }
    const MetricStat a = summarise(own_chain), b = summarise(ref_chain);
    std::printf("  the chain by the run's options: %.3f [%.3f, %.3f]; by the reference: %.3f [%.3f, %.3f]\n", a.mean, a.low,
                a.high, b.mean, b.low, b.high);
  });
}

}  // namespace hilorl::cli
