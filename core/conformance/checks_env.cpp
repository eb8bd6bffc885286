// Environment checks: spec sanity, seeded determinism, values within the declared spaces, episode
// semantics, the action contract (clipping, NaN / Inf rejection), skills, save / restore,
// isolation between instances and two instances on two threads.
#include <algorithm>
#include <cstddef>
#include <cstring>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "kit.hpp"

namespace hilorl::conformance {
namespace {

using Env = hilorl::Environment;

std::unique_ptr<Env> make_env(Context& ctx) { return std::make_unique<Env>(*ctx.record, ctx.opt.config, default_host()); }

std::string feature(const hlr_box& b, uint32_t i) {
  return std::to_string(i) + (b.names && b.names[i] ? " (" + std::string(b.names[i]) + ")" : "");
}

bool inside(double v, double lo, double hi) {
  double tol = 1e-9 * std::max(1.0, std::max(std::fabs(std::isfinite(lo) ? lo : 0), std::fabs(std::isfinite(hi) ? hi : 0)));
  return v >= lo - tol && v <= hi + tol;
}

// Observation finite and inside the box; fails naming the element.
void check_obs(const hlr_box& b, const double* obs, const std::string& where) {
  for (uint32_t i = 0; i < b.dim; ++i) {
    expect(std::isfinite(obs[i]), where + ": observation[" + feature(b, i) + "] is " + fmt(obs[i]));
    expect(inside(obs[i], b.low[i], b.high[i]), where + ": observation[" + feature(b, i) + "] = " + fmt(obs[i]) +
                                                    " is outside its bounds [" + fmt(b.low[i]) + ", " + fmt(b.high[i]) + "]");
  }
}

std::string err_of(const Env& e) {
  const char* m = e.api()->last_error ? e.api()->last_error(e.self()) : nullptr;
  return m && *m ? std::string(": ") + m : std::string();
}

// Runs an environment with seeded random actions, resetting (seed + episode) when an episode
// ends, and logs every number it sees so two runs can be compared bit for bit.
struct Runner {
  Env& env;
  uint64_t seed;
  Rng actions;
  std::vector<double> obs, act, log;
  uint32_t episode = 0, steps = 0, t = 0;
  bool check_values = true;
  Runner(Env& e, uint64_t s, uint64_t action_seed) : env(e), seed(s), actions(action_seed) {
    obs.resize(e.obs_dim());
    act.resize(e.act_dim());
  }
  void start() {
    env.reset(seed + 1000003ull * episode, obs.data());
    if (check_values) check_obs(env.spec().observation, obs.data(), "reset(seed " + std::to_string(seed) + ")");
    log.insert(log.end(), obs.begin(), obs.end());
    t = 0;
  }
  void step() {
    sample_box(actions, env.spec().action, act.data());
    hlr_step_result r = env.step(act.data(), obs.data());
    ++steps, ++t;
    std::string where = "step " + std::to_string(t) + " of episode " + std::to_string(episode);
    if (check_values) {
      check_obs(env.spec().observation, obs.data(), where);
      expect(std::isfinite(r.reward), where + ": reward is " + fmt(r.reward));
      expect(r.terminated <= 1 && r.truncated <= 1, where + ": terminated/truncated must be 0 or 1, got " +
                                                         std::to_string(r.terminated) + "/" + std::to_string(r.truncated));
    }
    log.insert(log.end(), obs.begin(), obs.end());
    log.push_back(r.reward);
    log.push_back(r.terminated);
    log.push_back(r.truncated);
    if (r.terminated || r.truncated) {
      ++episode;
      start();
    }
  }
  void run(uint32_t n) {
    start();
    for (uint32_t i = 0; i < n; ++i) step();
  }
};

uint32_t budget(const Context& ctx, const Env& e, uint32_t want) {
  return std::max<uint32_t>(1, std::min<uint32_t>({want, ctx.opt.max_steps, std::max<uint32_t>(e.spec().max_episode_steps, 1) * 2}));
}

void compare_logs(const std::vector<double>& a, const std::vector<double>& b, const std::string& what) {
  long k = first_difference(a, b);
  if (k < 0) return;
  std::string va = k < long(a.size()) ? fmt(a[k]) : "(ended)", vb = k < long(b.size()) ? fmt(b[k]) : "(ended)";
  fail(what + ": the logs differ at number " + std::to_string(k) + " (" + va + " vs " + vb + ")");
}

// ------------------------------------------------------------------------------- checks

void check_spec(Context& ctx) {
  auto env = make_env(ctx);
  // The plugin's own spec: the wrapper's copy has the ABI 1.1 capability fields cleared.
  hlr_env_spec s{};
  s.struct_size = sizeof s;
  expect(env->api()->get_spec(env->self(), &s) == HLR_OK, "get_spec failed" + err_of(*env));
  std::vector<std::string> p;
  expect(s.struct_size >= sizeof(hlr_env_spec) || s.struct_size == 0,
         "get_spec wrote struct_size " + std::to_string(s.struct_size));
  for (auto [box, name] : {std::pair{&s.observation, "observation"}, std::pair{&s.action, "action"}}) {
    if (box->dim == 0) {
      p.push_back(std::string(name) + " space is empty");
      continue;
    }
    if (!box->low || !box->high || !box->names) {
      p.push_back(std::string(name) + " space has a NULL low, high or names array");
      continue;
    }
    std::set<std::string> names;
    for (uint32_t i = 0; i < box->dim; ++i) {
      if (std::isnan(box->low[i]) || std::isnan(box->high[i])) p.push_back(std::string(name) + " bound " + std::to_string(i) + " is NaN");
      if (box->low[i] > box->high[i])
        p.push_back(std::string(name) + "[" + feature(*box, i) + "]: low " + fmt(box->low[i]) + " > high " + fmt(box->high[i]));
      if (!box->names[i] || !*box->names[i]) p.push_back(std::string(name) + " feature " + std::to_string(i) + " has no name");
      else if (!names.insert(box->names[i]).second) p.push_back(std::string(name) + " feature name '" + box->names[i] + "' repeats");
    }
  }
  for (uint32_t i = 0; i < s.action.dim && s.action.low; ++i)
    if (!std::isfinite(s.action.low[i]) || !std::isfinite(s.action.high[i]))
      p.push_back("action[" + feature(s.action, i) + "] has an infinite bound (actions must be clippable)");
  if (s.max_episode_steps == 0) p.push_back("max_episode_steps is 0");
  std::set<std::string> metrics;
  for (uint32_t i = 0; i < s.metric_count; ++i) {
    if (!s.metric_names || !s.metric_names[i] || !*s.metric_names[i]) p.push_back("metric " + std::to_string(i) + " has no name");
    else if (!metrics.insert(s.metric_names[i]).second) p.push_back("metric name '" + std::string(s.metric_names[i]) + "' repeats");
  }
  if (s.success_metric != UINT32_MAX && s.success_metric >= s.metric_count)
    p.push_back("success_metric " + std::to_string(s.success_metric) + " >= metric_count " + std::to_string(s.metric_count));
  if (env->capabilities().extensions) {
    // With get_extension the ABI 1.1 fields are left empty (env.h): the host ignores them.
    if (s.flags || s.skill_count || s.skills || s.default_predicates_json)
      p.push_back("has get_extension but also fills the ABI 1.1 fields flags / skill_count / skills / default_predicates_json");
  } else if (s.flags & ~(HLR_ENV_CAN_SAVE | HLR_ENV_CAN_RENDER | HLR_ENV_HAS_INITIATION)) {
    p.push_back("unknown flag bits " + std::to_string(s.flags));
  }
  std::set<std::string> hinted;
  for (const PredicateHint& h : env->predicate_hints()) {
    if (!hinted.insert(h.component).second) p.push_back("two predicate hints for " + h.component);
    try {
      if (!nlohmann::json::parse(h.config_json).is_object()) p.push_back("the predicate hint for " + h.component + " is not a JSON object");
    } catch (const std::exception& e) {
      p.push_back("the predicate hint for " + h.component + " is not valid JSON: " + e.what());
    }
  }
  expect(p.empty(), [&] {
    std::string o;
    for (auto& x : p) o += (o.empty() ? "" : "; ") + x;
    return o;
  }());
  // The spec is stable: a second get_spec gives the same description.
  hlr_env_spec again{};
  again.struct_size = sizeof again;
  expect(env->api()->get_spec(env->self(), &again) == HLR_OK, "second get_spec failed" + err_of(*env));
  expect(again.observation.dim == s.observation.dim && again.action.dim == s.action.dim &&
             again.max_episode_steps == s.max_episode_steps && again.metric_count == s.metric_count,
         "get_spec changed between calls");
}

// Writes an entry with a caller's struct_size smaller than the plugin's: no byte past it may change.
template <class S, class F>
void check_sized_write(const std::string& what, F&& fill) {
  struct {
    S entry;
    unsigned char tail[16];
  } buf;
  std::memset(static_cast<void*>(&buf), 0x5a, sizeof buf);
  const uint32_t older = static_cast<uint32_t>(offsetof(S, struct_size) + sizeof(uint32_t) + sizeof(void*));
  buf.entry.struct_size = older;
  expect(fill(&buf.entry) == HLR_OK, what + " failed with a caller's struct_size of " + std::to_string(older));
  const auto* bytes = reinterpret_cast<const unsigned char*>(&buf);
  for (size_t i = older; i < sizeof buf; ++i)
    expect(bytes[i] == 0x5a, what + " wrote past the caller's struct_size of " + std::to_string(older) + " (byte " + std::to_string(i) + ")");
}

void check_extensions(Context& ctx) {
  auto env = make_env(ctx);  // the wrapper refuses an extension that is incomplete or too small
  if (!env->capabilities().extensions)
    skip("built for ABI 1.0 / 1.1 (no get_extension): the host reads the capabilities from the spec flags and slots");
  const auto get = env->api()->get_extension;
  for (const char* id : {"", "hilorl.env.skills", "hilorl.env.skills/0", "hilorl.env.skills/999", "hilorl.env.state/1 ",
                         "HILORL.ENV.STATE/1", "hilorl.env.unknown/1", HLR_EXT_HOST_CONFIG})
    expect(get(env->self(), id) == nullptr,
           "get_extension(\"" + std::string(id) + "\") returned an extension for an id it cannot know (expected NULL)");
  std::string offered;
  for (const char* id : {HLR_EXT_ENV_SKILLS, HLR_EXT_ENV_INITIATION, HLR_EXT_ENV_STATE, HLR_EXT_ENV_RENDER_SVG,
                         HLR_EXT_ENV_PREDICATE_HINTS}) {
    const void* e = get(env->self(), id);
    expect(e == get(env->self(), id), std::string("get_extension(\"") + id + "\") returned another struct on a second call");
    if (e) offered += std::string(offered.empty() ? "" : ", ") + id;
  }
  if (const auto* e = static_cast<const hlr_env_skills*>(get(env->self(), HLR_EXT_ENV_SKILLS))) {
    hlr_skill_info info{};
    info.struct_size = sizeof info;
    expect(e->info(env->self(), e->count(env->self()), &info) != HLR_OK, "skills.info with an index out of range returned HLR_OK");
    check_sized_write<hlr_skill_info>("skills.info(0)", [&](hlr_skill_info* out) { return e->info(env->self(), 0, out); });
  }
  if (const auto* e = static_cast<const hlr_env_predicate_hints*>(get(env->self(), HLR_EXT_ENV_PREDICATE_HINTS))) {
    const uint32_t n = e->count(env->self());
    hlr_predicate_hint h{};
    h.struct_size = sizeof h;
    expect(e->get(env->self(), n, &h) != HLR_OK, "predicate_hints.get with an index out of range returned HLR_OK");
    if (n) check_sized_write<hlr_predicate_hint>("predicate_hints.get(0)", [&](hlr_predicate_hint* out) { return e->get(env->self(), 0, out); });
  }
  ctx.note = offered.empty() ? "no extensions" : offered;
}

void check_determinism(Context& ctx) {
  auto a = make_env(ctx), b = make_env(ctx);
  Rng r = ctx.rng("env.determinism");
  uint64_t seed = r.next() % 1000000, act_seed = r.next();
  uint32_t n = budget(ctx, *a, 200);
  Runner r1(*a, seed, act_seed), r2(*a, seed, act_seed), r3(*b, seed, act_seed);
  r1.check_values = r2.check_values = r3.check_values = false;
  r1.run(n);
  r2.run(n);
  r3.run(n);
  compare_logs(r1.log, r2.log, "same seed " + std::to_string(seed) + " and actions, same instance, two runs" + ctx.seed_note());
  compare_logs(r1.log, r3.log, "same seed " + std::to_string(seed) + " and actions, two instances" + ctx.seed_note());
  // Different seeds give different episodes (same actions, so only the seed differs).
  uint32_t m = std::min<uint32_t>(n, 30);
  Runner base(*a, seed, act_seed);
  base.check_values = false;
  base.run(m);
  for (uint64_t k = 1; k <= 6; ++k) {
    Runner other(*b, seed + 7919 * k, act_seed);
    other.check_values = false;
    other.run(m);
    if (!same_bits(base.log, other.log)) return;
  }
  fail("seeds " + std::to_string(seed) + " and six others gave identical episodes: reset ignores its seed" + ctx.seed_note());
}

void check_values(Context& ctx) {
  auto env = make_env(ctx);
  Rng r = ctx.rng("env.values");
  Runner run(*env, r.next() % 1000000, r.next());
  std::vector<double> m(env->spec().metric_count);
  run.start();
  uint32_t n = budget(ctx, *env, 3 * env->spec().max_episode_steps);
  for (uint32_t i = 0; i < n; ++i) {
    try {
      run.step();
    } catch (const Outcome& o) {
      fail(o.reason + " (episode seed " + std::to_string(run.seed + 1000003ull * run.episode) + ")" + ctx.seed_note());
    }
    if (!m.empty()) {
      env->metrics(m.data());
      for (size_t k = 0; k < m.size(); ++k)
        expect(std::isfinite(m[k]), "metric '" + std::string(env->spec().metric_names[k]) + "' is " + fmt(m[k]) + " at step " +
                                        std::to_string(run.t) + ctx.seed_note());
    }
  }
  const uint32_t succ = env->spec().success_metric;
  if (succ != UINT32_MAX && !m.empty())
    expect(m[succ] == 0.0 || m[succ] == 1.0, "the success metric is " + fmt(m[succ]) + ", expected 0 or 1");
}

void check_episode(Context& ctx) {
  auto env = make_env(ctx);
  const hlr_env_spec& s = env->spec();
  std::vector<double> obs(env->obs_dim()), act(env->act_dim());
  // Step before reset is a lifecycle error.
  for (uint32_t i = 0; i < s.action.dim; ++i) act[i] = 0.5 * (s.action.low[i] + s.action.high[i]);
  hlr_step_result res{sizeof(hlr_step_result), 0, 0, 0};
  hlr_status st = env->api()->step(env->self(), act.data(), obs.data(), &res);
  expect(st != HLR_OK, "step before reset returned HLR_OK (expected HLR_ERR_STATE)");
  std::string note;
  if (st != HLR_ERR_STATE) note = "step before reset returned " + status_text(st) + " instead of HLR_ERR_STATE; ";
  // Run episodes to their end: truncated exactly at max_episode_steps unless terminated earlier.
  const uint32_t limit = s.max_episode_steps;
  if (limit > 20 * ctx.opt.max_steps + 1000)
    skip("max_episode_steps " + std::to_string(limit) + " is beyond the step budget (raise --max-steps)");
  Rng r = ctx.rng("env.episode");
  bool reached_limit = false;
  for (int ep = 0; ep < 4 && !reached_limit; ++ep) {
    uint64_t seed = r.next() % 1000000;
    env->reset(seed, obs.data());
    for (uint32_t t = 1;; ++t) {
      // Later attempts hold the action at the centre of the box, which ends fewer episodes early.
      if (ep < 2) sample_box(r, s.action, act.data());
      else
        for (uint32_t i = 0; i < s.action.dim; ++i) act[i] = 0.5 * (s.action.low[i] + s.action.high[i]);
      res = {sizeof(hlr_step_result), 0, 0, 0};
      st = env->api()->step(env->self(), act.data(), obs.data(), &res);
      std::string where = "episode seed " + std::to_string(seed) + ", step " + std::to_string(t);
      expect(st == HLR_OK, where + ": step failed with " + status_text(st) + err_of(*env) + ctx.seed_note());
      expect(t <= limit, where + ": the episode ran past max_episode_steps " + std::to_string(limit) + ctx.seed_note());
      if (res.truncated) expect(t == limit, where + ": truncated before max_episode_steps " + std::to_string(limit) + ctx.seed_note());
      if (t == limit) expect(res.terminated || res.truncated, where + ": max_episode_steps reached but neither terminated nor truncated" + ctx.seed_note());
      if (res.terminated && res.truncated) note += "terminated and truncated both set at " + where + "; ";
      if (res.terminated || res.truncated) {
        reached_limit = reached_limit || t == limit;
        // Stepping an ended episode is a lifecycle error, and leaves the observation alone.
        hlr_status again = env->api()->step(env->self(), act.data(), obs.data(), &res);
        expect(again != HLR_OK, where + ": step after the episode ended returned HLR_OK (expected HLR_ERR_STATE)");
        if (again != HLR_ERR_STATE) note += "step after the end returned " + status_text(again) + " instead of HLR_ERR_STATE; ";
        break;
      }
    }
  }
  // Reset after the end starts the same episode as a fresh instance.
  auto fresh = make_env(ctx);
  std::vector<double> o1(env->obs_dim()), o2(env->obs_dim());
  env->reset(4242, o1.data());
  fresh->reset(4242, o2.data());
  compare_logs(o1, o2, "reset(4242) after finished episodes vs on a fresh instance");
  if (!reached_limit) note += "no episode reached max_episode_steps in 4 tries (all terminated), truncation unverified; ";
  if (!note.empty()) warn(note.substr(0, note.size() - 2));
}

void check_actions(Context& ctx) {
  auto test = make_env(ctx), ref = make_env(ctx);
  const hlr_box& A = test->spec().action;
  Rng r = ctx.rng("env.actions");
  uint64_t seed = r.next() % 1000000;
  std::vector<double> ot(test->obs_dim()), orf(test->obs_dim()), a(A.dim), clipped(A.dim);
  uint64_t episode = 0;
  auto restart = [&] {
    test->reset(seed + episode, ot.data());
    ref->reset(seed + episode, orf.data());
    ++episode;
  };
  restart();
  auto both = [&](const std::vector<double>& at, const std::vector<double>& ar, const std::string& what) {
    hlr_step_result rt{sizeof(hlr_step_result), 0, 0, 0}, rr = rt;
    hlr_status st = test->api()->step(test->self(), at.data(), ot.data(), &rt);
    expect(st == HLR_OK, what + ": step failed with " + status_text(st) + err_of(*test) +
                             " (env.h: out-of-bounds actions are clipped)" + ctx.seed_note());
    rr = ref->step(ar.data(), orf.data());
    check_obs(test->spec().observation, ot.data(), what);
    expect(std::isfinite(rt.reward), what + ": reward is " + fmt(rt.reward));
    compare_logs(ot, orf, what + ": the observation differs from the same step with the clipped action" + ctx.seed_note());
    expect(rt.reward == rr.reward && rt.terminated == rr.terminated && rt.truncated == rr.truncated,
           what + ": reward or flags differ from the same step with the clipped action" + ctx.seed_note());
    if (rt.terminated || rt.truncated) restart();
  };
  uint32_t n = std::min<uint32_t>(ctx.opt.max_steps, 60);
  for (uint32_t t = 0; t < n; ++t) {
    // At the bounds, then beyond them (near and very far): the result equals the clipped action.
    int mode = t % 3;
    for (uint32_t i = 0; i < A.dim; ++i) {
      double lo = A.low[i], hi = A.high[i], span = std::max(1.0, hi - lo);
      bool up = r.uniform() < 0.5;
      if (mode == 0) a[i] = up ? hi : lo;
      else if (mode == 1) a[i] = up ? hi + span * (0.01 + r.uniform()) : lo - span * (0.01 + r.uniform());
      else a[i] = up ? 1e300 : -1e300;
      clipped[i] = std::clamp(a[i], lo, hi);
    }
    both(a, clipped, "step " + std::to_string(t) + (mode == 0 ? " at the bounds" : " beyond the bounds"));
  }
  // NaN and Inf are rejected with HLR_ERR_NUMERIC and leave the state unchanged.
  std::string note;
  const double bad_values[] = {std::nan(""), INFINITY, -INFINITY};
  for (uint32_t i : std::set<uint32_t>{0u, A.dim - 1}) {
    for (double bad : bad_values) {
      sample_box(r, A, a.data());
      std::vector<double> b = a;
      b[i] = bad;
      hlr_step_result res{sizeof(hlr_step_result), 0, 0, 0};
      hlr_status st = test->api()->step(test->self(), b.data(), ot.data(), &res);
      std::string what = "action[" + feature(A, i) + "] = " + fmt(bad);
      expect(st != HLR_OK, what + " was accepted (env.h: NaN / Inf actions are rejected with HLR_ERR_NUMERIC)");
      if (st != HLR_ERR_NUMERIC) note += what + " gave " + status_text(st) + " instead of HLR_ERR_NUMERIC; ";
      const char* msg = test->api()->last_error(test->self());
      if (!msg || !*msg) note += what + " was rejected without a last_error message; ";
      // Then a valid step matches the reference that never saw the bad action.
      both(a, a, "the step after " + what + " (the rejected action changed the state)");
    }
  }
  if (!note.empty()) warn(note.substr(0, note.size() - 2));
}

void check_skills(Context& ctx) {
  auto env = make_env(ctx), twin = make_env(ctx);
  const hlr_env_spec& s = env->spec();
  const EnvCapabilities& caps = env->capabilities();
  const uint32_t count = env->skill_count();
  if (count == 0) skip("the environment declares no skills");
  std::vector<double> obs(env->obs_dim()), o2(env->obs_dim()), act(env->act_dim());
  hlr_status st = caps.skill_reset(env->self(), count, 1, obs.data());
  expect(st != HLR_OK, "skill_reset(" + std::to_string(count) + ") with " + std::to_string(count) +
                           " skills returned HLR_OK (expected an error)");
  double rew = 0;
  uint32_t done = 0;
  std::set<std::string> names;
  Rng r = ctx.rng("env.skills");
  for (uint32_t k = 0; k < count; ++k) {
    const std::string& name = env->skill_names()[k];  // the wrapper refuses a skill without a name
    const std::string who = "skill " + std::to_string(k) + " (" + name + ")";
    expect(names.insert(name).second, who + ": the name repeats");
    uint64_t seed = r.next() % 1000000;
    st = caps.skill_reset(env->self(), k, seed, obs.data());
    expect(st == HLR_OK, who + ": skill_reset failed with " + status_text(st) + err_of(*env));
    check_obs(s.observation, obs.data(), who + ": skill_reset");
    twin->skill_reset(k, seed, o2.data());
    compare_logs(obs, o2, who + ": skill_reset with the same seed on two instances" + ctx.seed_note());
    uint32_t n = std::min<uint32_t>(ctx.opt.max_steps, 40);
    for (uint32_t t = 1; t <= n; ++t) {
      sample_box(r, s.action, act.data());
      hlr_step_result a = env->step(act.data(), obs.data()), b = twin->step(act.data(), o2.data());
      check_obs(s.observation, obs.data(), who + ": step " + std::to_string(t));
      double rb = 0;
      uint32_t db = 0;
      st = caps.skill_status(env->self(), k, &rew, &done);
      expect(st == HLR_OK, who + ": skill_status failed with " + status_text(st) + err_of(*env));
      twin->skill_status(k, &rb, &db);
      expect(std::isfinite(rew), who + ": skill reward is " + fmt(rew) + " at step " + std::to_string(t) + ctx.seed_note());
      expect(done <= 1, who + ": done must be 0 or 1, got " + std::to_string(done));
      expect(rew == rb && done == db && same_bits(obs, o2), who + ": two instances with the same seed and actions disagree at step " +
                                                            std::to_string(t) + ctx.seed_note());
      if (a.terminated || a.truncated || b.terminated || b.truncated || done) break;
    }
  }
  st = caps.skill_status(env->self(), count, &rew, &done);
  expect(st != HLR_OK, "skill_status with an out-of-range skill returned HLR_OK");
}

void check_initiation(Context& ctx) {
  auto env = make_env(ctx), twin = make_env(ctx);  // the wrapper rejects a declaration without the function
  const hlr_env_spec& s = env->spec();
  const uint32_t count = env->skill_count();
  if (!env->has_initiation()) skip("the environment declares no initiation sets (every skill is available everywhere)");
  const auto available = env->capabilities().skill_available;
  std::vector<double> obs(env->obs_dim()), o2(env->obs_dim()), act(env->act_dim());
  std::vector<uint32_t> a(count), b(count);
  std::vector<uint32_t> seen(count, 0);
  Rng r = ctx.rng("env.initiation");
  const uint32_t episodes = 3, n = std::min<uint32_t>(ctx.opt.max_steps, 60);
  for (uint32_t e = 0; e < episodes; ++e) {
    const uint64_t seed = r.next() % 1000000;
    env->reset(seed, obs.data());
    twin->reset(seed, o2.data());
    for (uint32_t t = 0; t <= n; ++t) {
      const std::string at = "episode " + std::to_string(e) + ", step " + std::to_string(t) + ctx.seed_note();
      std::fill(a.begin(), a.end(), 7u);
      hlr_status st = available(env->self(), a.data());
      expect(st == HLR_OK, "skill_available failed with " + status_text(st) + err_of(*env) + " at " + at);
      available(twin->self(), b.data());
      uint32_t any = 0;
      for (uint32_t k = 0; k < count; ++k) {
        expect(a[k] <= 1, "skill_available wrote " + std::to_string(a[k]) + " for skill " + std::to_string(k) + " (expected 0 or 1) at " + at);
        any += a[k];
        seen[k] += a[k];
      }
      expect(any > 0, "no skill is available at " + at + " (initiation sets must cover every state)");
      expect(a == b, "two instances with the same seed and actions disagree on skill_available at " + at);
      if (t == n) break;
      sample_box(r, s.action, act.data());
      hlr_step_result x = env->step(act.data(), obs.data());
      twin->step(act.data(), o2.data());
      if (x.terminated || x.truncated) break;
    }
  }
  std::string never;
  for (uint32_t k = 0; k < count; ++k)
    if (!seen[k]) never += env->skill_names()[k] + ", ";
  if (!never.empty()) warn("never available on these random episodes: " + never.substr(0, never.size() - 2));
}

std::vector<uint8_t> save_blob(Env& e, const std::string& what) {
  uint64_t size = 0;
  const auto save = e.capabilities().save_state;
  hlr_status st = save(e.self(), nullptr, 0, &size);
  expect(st == HLR_ERR_BUFFER_TOO_SMALL || (st == HLR_OK && size == 0),
         what + ": save_state(NULL, 0) returned " + status_text(st) + " (expected HLR_ERR_BUFFER_TOO_SMALL and the size)" + err_of(e));
  expect(size > 0, what + ": save_state reported a size of 0");
  std::vector<uint8_t> blob(size);
  uint64_t got = 0;
  st = save(e.self(), blob.data(), blob.size(), &got);
  expect(st == HLR_OK, what + ": save_state failed with " + status_text(st) + err_of(e));
  expect(got == size, what + ": save_state wrote " + std::to_string(got) + " bytes after announcing " + std::to_string(size));
  return blob;
}

void check_render(Context& ctx) {
  auto env = make_env(ctx);
  std::vector<double> obs(env->obs_dim());
  Rng r = ctx.rng("env.render");
  uint64_t seed = r.next() % 1000000;
  env->reset(seed, obs.data());
  const auto render = env->capabilities().render_svg;
  if (!render) {
    // An ABI 1.1 plugin may have the slot without the flag (a 1.2 plugin has no such slot).
    const auto slot = env->capabilities().extensions ? nullptr : env->api()->render_svg;
    uint64_t size = 0;
    hlr_status st = slot ? slot(env->self(), nullptr, 0, &size) : HLR_ERR_UNSUPPORTED;
    if (st == HLR_OK || st == HLR_ERR_BUFFER_TOO_SMALL) warn("render_svg works but HLR_ENV_CAN_RENDER is not announced");
    skip("the environment does not render (no " HLR_EXT_ENV_RENDER_SVG ")");
  }
  // A frame mid-episode, as the run report renders them.
  std::vector<double> act(env->act_dim());
  for (int k = 0; k < 3; ++k) {
    sample_box(r, env->spec().action, act.data());
    hlr_step_result res = env->step(act.data(), obs.data());
    if (res.terminated || res.truncated) break;
  }
  const std::string where = " (after reset(seed " + std::to_string(seed) + ") and up to 3 steps)" + ctx.seed_note();
  uint64_t size = 0;
  hlr_status st = render(env->self(), nullptr, 0, &size);
  expect(st == HLR_ERR_BUFFER_TOO_SMALL, "render_svg(NULL, 0) returned " + status_text(st) +
                                             " (expected HLR_ERR_BUFFER_TOO_SMALL and the size)" + err_of(*env) + where);
  expect(size > 0, "render_svg reported a size of 0" + where);
  // Guard bytes after the announced size catch an overrun.
  std::vector<char> buf(size + 16, '\x5a');
  uint64_t got = 0;
  st = render(env->self(), buf.data(), size, &got);
  expect(st == HLR_OK, "render_svg failed with " + status_text(st) + err_of(*env) + where);
  expect(got <= size, "render_svg wrote " + std::to_string(got) + " bytes after announcing " + std::to_string(size) + where);
  for (size_t i = size; i < buf.size(); ++i) expect(buf[i] == '\x5a', "render_svg wrote past the buffer it was given" + where);
  std::string svg(buf.data(), strnlen(buf.data(), got));
  expect(svg.find("<svg") != std::string::npos && svg.find("</svg>") != std::string::npos,
         "render_svg did not write an SVG document (no <svg ...> ... </svg>): '" + svg.substr(0, 60) + "'" + where);
  ctx.note = "a frame of " + std::to_string(svg.size()) + " bytes";
}

void check_save_restore(Context& ctx) {
  auto a = make_env(ctx);
  if (!a->can_save()) {
    const auto slot = a->capabilities().extensions ? nullptr : a->api()->save_state;
    uint64_t size = 0;
    std::vector<double> obs(a->obs_dim());
    a->reset(1, obs.data());
    hlr_status st = slot ? slot(a->self(), nullptr, 0, &size) : HLR_ERR_UNSUPPORTED;
    if (st == HLR_OK || st == HLR_ERR_BUFFER_TOO_SMALL) warn("save_state works but HLR_ENV_CAN_SAVE is not announced");
    skip("the environment cannot save its state (no " HLR_EXT_ENV_STATE ")");
  }
  Rng r = ctx.rng("env.save_restore");
  uint64_t seed = r.next() % 1000000, act_seed = r.next();
  // Play a few steps, save, then record what happens next.
  Runner run(*a, seed, act_seed);
  run.check_values = false;
  run.start();
  uint32_t k = 3 + static_cast<uint32_t>(r.next() % 8);
  for (uint32_t i = 0; i < k; ++i) run.step();
  std::vector<uint8_t> blob = save_blob(*a, "mid-episode");
  std::vector<double> m0(a->spec().metric_count), m1(m0.size());
  uint32_t n = std::min<uint32_t>(ctx.opt.max_steps, 30);
  auto continue_from = [&](Env& e) {
    Runner cont(e, seed, act_seed);
    cont.check_values = false;
    cont.actions = run.actions;  // the same future actions
    cont.episode = run.episode;
    for (uint32_t i = 0; i < n; ++i) cont.step();
    return cont.log;
  };
  std::vector<double> expected = continue_from(*a);
  if (!m0.empty()) a->metrics(m0.data());
  // A fresh instance, reset elsewhere, then restored: same future, byte-identical re-save.
  auto b = make_env(ctx);
  std::vector<double> obs(b->obs_dim());
  b->reset(seed + 1, obs.data());
  const auto restore = b->capabilities().restore_state;
  hlr_status st = restore(b->self(), blob.data(), blob.size());
  expect(st == HLR_OK, "restore_state into a fresh instance failed with " + status_text(st) + err_of(*b));
  std::vector<uint8_t> again = save_blob(*b, "after restore");
  expect(again == blob, "re-saving right after restore_state gives a different blob (" + std::to_string(again.size()) + " vs " +
                            std::to_string(blob.size()) + " bytes): the state is not fully restored");
  compare_logs(continue_from(*b), expected, "after restore_state into a fresh instance, the same actions" + ctx.seed_note());
  if (!m1.empty()) {
    b->metrics(m1.data());
    compare_logs(m1, m0, "metrics after the restored run");
  }
  // Restoring into the original instance rewinds it.
  a->restore_state(blob);
  compare_logs(continue_from(*a), expected, "after restore_state into the same instance" + ctx.seed_note());
  // Empty and truncated blobs are errors; a random blob should be.
  std::string note;
  std::vector<uint8_t> junk(blob.size());
  for (auto& x : junk) x = static_cast<uint8_t>(r.next());
  uint8_t one = 0;
  struct Bad {
    const uint8_t* p;
    uint64_t n;
    std::string what;
    bool required;
  };
  for (const Bad& bad : {Bad{&one, 0, "an empty blob", true}, Bad{blob.data(), blob.size() / 2, "a blob cut in half", true},
                         Bad{blob.data(), blob.size() - 1, "a blob missing its last byte", true},
                         Bad{junk.data(), junk.size(), "a random blob of the right size", false}}) {
    st = restore(b->self(), bad.p, bad.n);
    if (st == HLR_OK) {
      if (bad.required) fail("restore_state accepted " + bad.what);
      note += "restore_state accepted " + bad.what + "; ";
      b->restore_state(blob);
    } else if (st != HLR_ERR_CORRUPT) {
      note += bad.what + " gave " + status_text(st) + " instead of HLR_ERR_CORRUPT; ";
    }
  }
  // After the rejections the instance still holds the restored state.
  b->restore_state(blob);
  compare_logs(continue_from(*b), expected, "after rejected blobs and a good restore" + ctx.seed_note());
  if (!note.empty()) warn(note.substr(0, note.size() - 2));
}

void check_isolation(Context& ctx) {
  Rng r = ctx.rng("env.isolation");
  uint64_t s1 = r.next() % 1000000, s2 = r.next() % 1000000, a1 = r.next(), a2 = r.next();
  uint32_t n = budget(ctx, *make_env(ctx), 120);
  std::vector<double> ref1, ref2;
  {
    auto e = make_env(ctx);
    Runner x(*e, s1, a1);
    x.check_values = false;
    x.run(n);
    ref1 = x.log;
  }
  {
    auto e = make_env(ctx);
    Runner x(*e, s2, a2);
    x.check_values = false;
    x.run(n);
    ref2 = x.log;
  }
  // Interleave two instances step by step, with a third created and destroyed in between.
  auto e1 = make_env(ctx), e2 = make_env(ctx);
  Runner x(*e1, s1, a1), y(*e2, s2, a2);
  x.check_values = y.check_values = false;
  x.start();
  y.start();
  std::unique_ptr<Env> third;
  for (uint32_t i = 0; i < n; ++i) {
    x.step();
    y.step();
    if (i == n / 3) {
      third = make_env(ctx);
      std::vector<double> o(third->obs_dim());
      third->reset(s1 ^ 0xabcdef, o.data());
    }
    if (i == 2 * n / 3) third.reset();
  }
  compare_logs(x.log, ref1, "instance A interleaved with instance B differs from A alone: instances share state" + ctx.seed_note());
  compare_logs(y.log, ref2, "instance B interleaved with instance A differs from B alone: instances share state" + ctx.seed_note());
}

void check_threads(Context& ctx) {
  Rng r = ctx.rng("env.threads");
  uint64_t s[2] = {r.next() % 1000000, r.next() % 1000000}, a[2] = {r.next(), r.next()};
  uint32_t n = budget(ctx, *make_env(ctx), 300);
  std::vector<double> ref[2], got[2];
  for (int k = 0; k < 2; ++k) {
    auto e = make_env(ctx);
    Runner x(*e, s[k], a[k]);
    x.check_values = false;
    x.run(n);
    ref[k] = x.log;
  }
  std::string errors[2];
  auto work = [&](int k) {
    try {
      auto e = make_env(ctx);  // created on its own thread: create is thread-safe
      Runner x(*e, s[k], a[k]);
      x.check_values = false;
      x.run(n);
      got[k] = x.log;
    } catch (const Outcome& o) {
      errors[k] = o.reason;
    } catch (const std::exception& e) {
      errors[k] = e.what();
    }
  };
  std::thread t0(work, 0), t1(work, 1);
  t0.join();
  t1.join();
  for (int k = 0; k < 2; ++k) {
    expect(errors[k].empty(), "thread " + std::to_string(k) + ": " + errors[k]);
    compare_logs(got[k], ref[k], "thread " + std::to_string(k) + " (two instances on two threads) differs from the same run alone" +
                                     ctx.seed_note());
  }
}

}  // namespace

void add_env_checks(std::vector<Check>& out) {
  const uint32_t E = HLR_KIND_ENV;
  out.push_back({"env.spec", E, "spaces non-empty with low <= high and unique names; metrics, flags and predicate hints valid; no 1.1 fields beside get_extension", check_spec});
  out.push_back({"env.extensions", E, "get_extension: unknown ids give NULL; offered extensions complete, stable, bounds-checked, within the caller's struct_size", check_extensions});
  out.push_back({"env.determinism", E, "same seed and actions give bit-identical episodes (same or fresh instance); other seeds differ", check_determinism});
  out.push_back({"env.values", E, "observations finite and within bounds, rewards and metrics finite, flags 0/1", check_values});
  out.push_back({"env.episode", E, "step before reset / after the end is HLR_ERR_STATE; truncated exactly at max_episode_steps", check_episode});
  out.push_back({"env.actions", E, "actions at/beyond the bounds act as clipped; NaN/Inf give HLR_ERR_NUMERIC and change nothing", check_actions});
  out.push_back({"env.skills", E, "skills named uniquely; skill_reset/skill_status seeded, finite, consistent; bad indices are errors", check_skills});
  out.push_back({"env.initiation", E, "skill_available (if declared): 0/1 per skill, at least one available, seeded and consistent", check_initiation});
  out.push_back({"env.save_restore", E, "save/restore round trip: same future, byte-identical re-save; empty/truncated blobs rejected", check_save_restore});
  out.push_back({"env.render", E, "render_svg (if offered): two-call idiom, no overrun, an SVG document", check_render});
  out.push_back({"env.isolation", E, "interleaved instances behave as if alone (no shared state)", check_isolation});
  out.push_back({"env.threads", E, "two instances on two threads give the same episodes as alone", check_threads});
}

}  // namespace hilorl::conformance
