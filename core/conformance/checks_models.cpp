// Checks of the model components: predicate generators, policies and planners.
//
// They need context the plugin does not provide: an observation space for a predicate generator
// (a synthetic box, or a loaded environment's space and default predicates), spaces for a policy
// and input / option counts for a planner (synthetic unless --env names an environment).
#include <algorithm>
#include <cstring>
#include <functional>
#include <regex>
#include <set>

#include "kit.hpp"

namespace hilorl::conformance {
namespace {

std::string last_error(const void* api_table, void* self) {
  auto* api = static_cast<const hlr_env_api*>(api_table);  // last_error has the same slot in every table
  const char* m = api->last_error ? api->last_error(self) : nullptr;
  return m && *m ? std::string(": ") + m : std::string();
}

// The environment named by --env, from the tested plugin or the search path.
std::unique_ptr<Environment> named_env(Context& ctx, EnvSource& src) {
  for (const ComponentRecord* rec : src.envs(ctx))
    if (ctx.opt.env == rec->component->id) return std::make_unique<Environment>(*rec, ctx.opt.env_config, default_host());
  fail("--env " + ctx.opt.env + ": no such environment in the plugin or on the plugin search path");
}

// A batch and the same rows one at a time may round differently (matrix-matrix vs matrix-vector
// kernels), so they are compared with a tight relative tolerance rather than bit for bit.
bool close(double a, double b) { return std::fabs(a - b) <= 1e-9 * std::max({1.0, std::fabs(a), std::fabs(b)}); }

// ------------------------------------------------------------------------------ predicates

struct PredSetup {
  OwnedBox box;
  std::string config;
  std::string context;  // says which space was used
  std::unique_ptr<PredicateGenerator> make(Context& ctx) {
    hlr_box b = box.view();
    return std::make_unique<PredicateGenerator>(*ctx.record, config, default_host(), b);
  }
};

// Find an observation space (and config) the generator binds to with at least one predicate.
PredSetup pred_setup(Context& ctx) {
  EnvSource src;
  std::vector<std::string> tried;
  auto attempt = [&](OwnedBox box, const std::string& cfg, const std::string& what, PredSetup& out) {
    try {
      PredSetup s{std::move(box), cfg, what};
      auto g = s.make(ctx);
      if (g->count() == 0) {
        tried.push_back(what + ": 0 predicates");
        return false;
      }
      out = std::move(s);
      return true;
    } catch (const std::exception& e) {
      tried.push_back(what + ": " + e.what());
      return false;
    }
  };
  PredSetup out;
  if (!ctx.opt.env.empty()) {
    auto env = named_env(ctx, src);
    std::string cfg = ctx.opt.config;
    if (const std::string* hint = env->predicate_hint(ctx.id()); cfg == "{}" && hint) cfg = *hint;
    if (attempt(copy_box(env->spec().observation), cfg, ctx.opt.env + "'s observation space", out)) return out;
    fail("bind to " + ctx.opt.env + "'s observation space failed: " + tried.back());
  }
  if (attempt(synthetic_box(8, -1, 1, "x"), ctx.opt.config, "a synthetic box x0..x7 in [-1, 1]", out)) return out;
  // Each environment's own space, with its hinted config for this generator.
  for (const ComponentRecord* rec : src.envs(ctx)) {
    try {
      Environment env(*rec, "{}", default_host());
      std::string id = rec->component->id;
      const std::string* hint = env.predicate_hint(ctx.id());
      if (ctx.opt.config == "{}" && hint) {
        if (attempt(copy_box(env.spec().observation), *hint, id + "'s observation space and default predicates", out)) return out;
      } else if (attempt(copy_box(env.spec().observation), ctx.opt.config, id + "'s observation space", out)) {
        return out;
      }
    } catch (const std::exception&) {
    }
  }
  std::string all;
  for (auto& t : tried) all += (all.empty() ? "" : "; ") + t;
  fail("no observation space gave predicates (supply one with --env or --config): " + all);
}

void random_rows(Rng& r, const hlr_box& b, uint32_t rows, std::vector<double>& out) {
  out.resize(size_t(rows) * b.dim);
  for (uint32_t k = 0; k < rows; ++k) sample_box(r, b, out.data() + size_t(k) * b.dim);
}

void check_pred_count(Context& ctx) {
  PredSetup s = pred_setup(ctx);
  auto g = s.make(ctx);
  uint32_t n = g->count();
  Rng r = ctx.rng("predicates.count");
  hlr_box b = s.box.view();
  std::vector<double> obs, out(n * 4);
  random_rows(r, b, 4, obs);
  for (int i = 0; i < 3; ++i) {
    g->evaluate(4, obs.data(), out.data());
    uint32_t again = g->api()->count(g->self());
    expect(again == n, "count changed from " + std::to_string(n) + " to " + std::to_string(again) + " after evaluate");
  }
  auto h = s.make(ctx);
  expect(h->count() == n, "a second instance with the same config and space has " + std::to_string(h->count()) +
                              " predicates instead of " + std::to_string(n));
  for (uint32_t i = 0; i < n; ++i)
    expect(std::string(g->describe(i).id) == h->describe(i).id, "predicate " + std::to_string(i) + " has a different id in a second instance");
  ctx.note = std::to_string(n) + " predicates; context: " + s.context;
}

// The features a predicate says it reads lie inside the observation it was bound to.
void check_sources(const hlr_predicate_info& info, uint32_t i, uint32_t dim, const std::string& where) {
  std::string who = "predicate " + std::to_string(i) + " (" + (info.id ? info.id : "") + ")";
  expect(info.source_count == 0 || info.sources, who + ": source_count > 0 but sources is NULL" + where);
  for (uint32_t k = 0; k < info.source_count; ++k)
    expect(info.sources[k] < dim, who + ": source feature " + std::to_string(info.sources[k]) + " >= observation dim " +
                                      std::to_string(dim) + where);
}

void check_pred_describe(Context& ctx) {
  PredSetup s = pred_setup(ctx);
  auto g = s.make(ctx);
  const uint32_t n = g->count(), dim = static_cast<uint32_t>(s.box.low.size());
  std::set<std::string> ids;
  std::vector<const char*> first_ids;
  std::vector<std::string> copies;
  for (uint32_t i = 0; i < n; ++i) {
    hlr_predicate_info info{};
    info.struct_size = sizeof info;
    hlr_status st = g->api()->describe(g->self(), i, &info);
    std::string who = "predicate " + std::to_string(i);
    expect(st == HLR_OK, who + ": describe failed with " + status_text(st) + last_error(g->api(), g->self()));
    expect(info.id && *info.id, who + ": id is empty");
    expect(info.text && *info.text, who + " (" + info.id + "): text is empty");
    expect(ids.insert(info.id).second, who + ": id '" + std::string(info.id) + "' repeats");
    check_sources(info, i, dim, "");
    first_ids.push_back(info.id);
    copies.emplace_back(info.id);
  }
  // The strings stay valid for the instance's lifetime.
  for (uint32_t i = 0; i < n; ++i) g->describe((i * 7919u) % n);
  for (uint32_t i = 0; i < n; ++i)
    expect(copies[i] == first_ids[i], "predicate " + std::to_string(i) + ": the id string changed after later describe calls "
                                                                           "(strings must stay valid for the instance's lifetime)");
  hlr_predicate_info info{};
  info.struct_size = sizeof info;
  expect(g->api()->describe(g->self(), n, &info) != HLR_OK, "describe(" + std::to_string(n) + ") past the end returned HLR_OK");
}

// Every output of `g` for the rows `obs` is finite and in [0, 1]; `where(k)` says where row k
// came from, `names` (optional) names the features shown.
void check_outputs(PredicateGenerator& g, const hlr_box& b, const std::vector<double>& obs,
                   const std::function<std::string(uint32_t)>& where, bool named, const std::string& seed_note) {
  const uint32_t n = g.count(), rows = static_cast<uint32_t>(obs.size() / b.dim);
  std::vector<double> out(size_t(rows) * n);
  g.evaluate(rows, obs.data(), out.data());
  for (uint32_t k = 0; k < rows; ++k)
    for (uint32_t j = 0; j < n; ++j) {
      double v = out[size_t(k) * n + j];
      if (std::isfinite(v) && v >= 0.0 && v <= 1.0) continue;
      std::string row;
      for (uint32_t i = 0; i < b.dim && i < 12; ++i)
        row += (i ? ", " : "") + (named && b.names[i] ? std::string(b.names[i]) + " = " : std::string()) +
               fmt(obs[size_t(k) * b.dim + i]);
      fail("predicate " + std::to_string(j) + " (" + g.describe(j).id + ") = " + fmt(v) + ", outside [0, 1], " + where(k) +
           " [" + row + (b.dim > 12 ? ", ..." : "") + "]" + seed_note);
    }
}

// Observations an environment really produces: reset, then seeded uniform actions (episodes 0
// and 1) or bang-bang actions at the bounds (episode 2), which drive the state to its extremes.
// Row k's origin goes into where[k]. An environment error ends the rollouts early.
void rollouts(Environment& env, Rng& r, uint32_t max_steps, std::vector<double>& obs, std::vector<std::string>& where) {
  const hlr_box& a = env.spec().action;
  const uint32_t d = env.obs_dim(), steps = std::max<uint32_t>(1, std::min(max_steps, env.spec().max_episode_steps));
  std::vector<double> o(d), act(a.dim);
  const std::string id = env.id();
  try {
    for (uint32_t ep = 0; ep < 3; ++ep) {
      const uint64_t seed = r.next() % 1000000;
      const std::string how = ep < 2 ? "random actions" : "bang-bang actions";
      env.reset(seed, o.data());
      obs.insert(obs.end(), o.begin(), o.end());
      where.push_back("after reset of " + id + " (seed " + std::to_string(seed) + ")");
      for (uint32_t t = 1; t <= steps; ++t) {
        if (ep < 2) sample_box(r, a, act.data());
        else
          for (uint32_t i = 0; i < a.dim; ++i) act[i] = r.next() % 2 ? a.high[i] : a.low[i];
        hlr_step_result res = env.step(act.data(), o.data());
        obs.insert(obs.end(), o.begin(), o.end());
        where.push_back("at step " + std::to_string(t) + " of an episode of " + id + " (reset seed " + std::to_string(seed) +
                        ", " + how + ")");
        if (res.terminated || res.truncated) break;
      }
    }
  } catch (const Error&) {
    // The environment's own checks report its errors; the rows so far are still real ones.
  }
}

void check_pred_range(Context& ctx) {
  PredSetup s = pred_setup(ctx);
  auto g = s.make(ctx);
  hlr_box b = s.box.view();
  Rng r = ctx.rng("predicates.range");
  const uint32_t rows = 96;
  std::vector<double> obs;
  random_rows(r, b, rows, obs);
  // Half the rows: extreme finite values, at, beyond and far beyond the bounds.
  const double extremes[] = {0.0, -0.0, 1e-310, -1e-310, 1e6, -1e6, 1e300, -1e300, 1.0, -1.0};
  for (uint32_t k = rows / 2; k < rows; ++k)
    for (uint32_t i = 0; i < b.dim; ++i) {
      double lo = b.low[i], hi = b.high[i];
      uint64_t pick = r.next() % 14;
      double& v = obs[size_t(k) * b.dim + i];
      if (pick < 10) v = extremes[pick];
      else if (pick == 10 && std::isfinite(lo)) v = lo;
      else if (pick == 11 && std::isfinite(hi)) v = hi;
      else if (pick == 12 && std::isfinite(hi)) v = std::nextafter(hi, INFINITY);
      else if (pick == 13 && std::isfinite(lo)) v = std::nextafter(lo, -INFINITY);
    }
  check_outputs(*g, b, obs, [](uint32_t) { return std::string("for the observation"); }, false, ctx.seed_note());
  // Synthetic rows miss the values an environment really produces (exact step fractions, joint
  // limits, ties between features): the generator also sees the episodes of every environment
  // whose space it binds to (only --env's, if given).
  EnvSource src;
  std::vector<const ComponentRecord*> envs;
  if (!ctx.opt.env.empty()) {
    for (const ComponentRecord* rec : src.envs(ctx))
      if (ctx.opt.env == rec->component->id) envs.push_back(rec);
    if (envs.empty()) fail("--env " + ctx.opt.env + ": no such environment in the plugin or on the plugin search path");
  } else {
    envs = src.envs(ctx);
  }
  std::string used;
  size_t total = 0;
  for (const ComponentRecord* rec : envs) {
    const std::string id = rec->component->id;
    std::unique_ptr<Environment> env;
    std::unique_ptr<PredicateGenerator> h;
    OwnedBox space;
    try {
      env = std::make_unique<Environment>(*rec, ctx.opt.env.empty() ? "{}" : ctx.opt.env_config, default_host());
      std::string cfg = ctx.opt.config;
      if (const std::string* hint = env->predicate_hint(ctx.id()); cfg == "{}" && hint) cfg = *hint;
      space = copy_box(env->spec().observation);
      hlr_box sb = space.view();
      h = std::make_unique<PredicateGenerator>(*ctx.record, cfg, default_host(), sb);
    } catch (const std::exception& e) {
      if (!ctx.opt.env.empty()) fail("bind to " + id + "'s observation space failed: " + e.what());
      continue;  // made for other spaces
    }
    if (h->count() == 0) continue;
    hlr_box sb = space.view();
    const std::string in = " (bound to " + id + "'s observation space)";
    for (uint32_t i = 0; i < h->count(); ++i) check_sources(h->describe(i), i, sb.dim, in);
    std::vector<double> eobs;
    std::vector<std::string> where;
    Rng er = ctx.rng("predicates.range." + id);
    rollouts(*env, er, std::min<uint32_t>(ctx.opt.max_steps, 64), eobs, where);
    if (where.empty()) continue;
    check_outputs(*h, sb, eobs, [&](uint32_t k) { return where[k] + ", observation"; }, true, ctx.seed_note());
    total += where.size();
    used += (used.empty() ? "" : ", ") + id;
  }
  ctx.note = std::to_string(rows) + " synthetic rows in " + s.context +
             (used.empty() ? "; no environment's space binds" : "; " + std::to_string(total) + " observations from episodes of " + used);
}

void check_pred_batch(Context& ctx) {
  PredSetup s = pred_setup(ctx);
  auto g = s.make(ctx), h = s.make(ctx);
  const uint32_t n = g->count();
  hlr_box b = s.box.view();
  Rng r = ctx.rng("predicates.batch");
  const uint32_t rows = 23;
  std::vector<double> obs, batch(size_t(rows) * n), again(batch.size()), other(batch.size()), one(n);
  random_rows(r, b, rows, obs);
  g->evaluate(rows, obs.data(), batch.data());
  g->evaluate(rows, obs.data(), again.data());
  expect(same_bits(batch, again), "evaluating the same batch twice gave different values" + ctx.seed_note());
  h->evaluate(rows, obs.data(), other.data());
  expect(same_bits(batch, other), "a second instance gives different values for the same batch" + ctx.seed_note());
  for (uint32_t k = 0; k < rows; ++k) {
    g->evaluate(1, obs.data() + size_t(k) * b.dim, one.data());
    for (uint32_t j = 0; j < n; ++j)
      expect(close(one[j], batch[size_t(k) * n + j]), "row " + std::to_string(k) + ", predicate " + std::to_string(j) + ": " +
                                                     fmt(batch[size_t(k) * n + j]) + " in a batch of " + std::to_string(rows) +
                                                     " but " + fmt(one[j]) + " alone" + ctx.seed_note());
  }
  // An empty batch does nothing and does not crash.
  double dummy_in = 0, dummy_out = -7;
  g->api()->evaluate(g->self(), 0, &dummy_in, &dummy_out);
  expect(dummy_out == -7, "evaluate with batch 0 wrote to the output");
}

// ------------------------------------------------------------------------------ policy

struct PolicySetup {
  OwnedBox obs, act;
  std::unique_ptr<Policy> make(Context& ctx, uint64_t seed) {
    hlr_box o = obs.view(), a = act.view();
    return std::make_unique<Policy>(*ctx.record, ctx.opt.config, default_host(), o, a, seed);
  }
};

PolicySetup policy_setup(Context& ctx) {
  PolicySetup s;
  if (!ctx.opt.env.empty()) {
    EnvSource src;
    auto env = named_env(ctx, src);
    s.obs = copy_box(env->spec().observation);
    s.act = copy_box(env->spec().action);
    return s;
  }
  // Asymmetric bounds catch policies that assume [-1, 1].
  s.obs = synthetic_box(5, -2, 2, "o");
  s.obs.low[4] = 0, s.obs.high[4] = 10;
  s.act = synthetic_box(2, -1, 1, "a");
  s.act.low[1] = 0, s.act.high[1] = 3;
  std::string first_error;
  try {
    s.make(ctx, 1);
    return s;
  } catch (const std::exception& e) {
    first_error = e.what();
  }
  // A policy made for one task (e.g. a scripted controller) binds only to that task's spaces.
  EnvSource src;
  for (const ComponentRecord* rec : src.envs(ctx)) {
    try {
      Environment env(*rec, "{}", default_host());
      PolicySetup t;
      t.obs = copy_box(env.spec().observation);
      t.act = copy_box(env.spec().action);
      t.make(ctx, 1);
      ctx.note = std::string("spaces of ") + rec->component->id;
      return t;
    } catch (const std::exception&) {
    }
  }
  fail("bind failed on synthetic spaces and on every environment's spaces (name one with --env): " + first_error);
}

// Feed seeded transitions and run updates (a short burst of learning).
void train(Policy& p, PolicySetup& s, Rng& r, uint32_t transitions, uint32_t updates) {
  hlr_box o = s.obs.view(), a = s.act.view();
  std::vector<double> x(o.dim), x2(o.dim), u(a.dim);
  p.episode_start();
  for (uint32_t t = 0; t < transitions; ++t) {
    sample_box(r, o, x.data());
    p.act(1, x.data(), true, u.data());
    sample_box(r, o, x2.data());
    double reward = -std::fabs(u[0] - 0.3) + 0.1 * x[0];
    bool term = r.next() % 16 == 0;
    p.observe(x.data(), u.data(), reward, x2.data(), term);
    if (term) p.episode_start();
  }
  for (uint32_t k = 0; k < updates; ++k) {
    hlr_policy_stats st = p.update(4);
    if (st.updates > 0)
      expect(std::isfinite(st.critic_loss) && std::isfinite(st.actor_loss) && std::isfinite(st.q_mean),
             "update returned non-finite statistics (critic " + fmt(st.critic_loss) + ", actor " + fmt(st.actor_loss) + ")");
  }
}

std::vector<double> actions(Policy& p, PolicySetup& s, const std::vector<double>& obs, bool explore) {
  uint32_t rows = static_cast<uint32_t>(obs.size() / s.obs.low.size());
  std::vector<double> a(size_t(rows) * s.act.low.size());
  p.act(rows, obs.data(), explore, a.data());
  return a;
}

void check_policy_determinism(Context& ctx) {
  PolicySetup s = policy_setup(ctx);
  Rng r = ctx.rng("policy.determinism");
  uint64_t seed = r.next();
  auto p = s.make(ctx, seed), q = s.make(ctx, seed);
  std::vector<double> obs;
  hlr_box o = s.obs.view();
  random_rows(r, o, 16, obs);
  auto a1 = actions(*p, s, obs, false), a2 = actions(*p, s, obs, false), a3 = actions(*q, s, obs, false);
  expect(same_bits(a1, a2), "act with exploration off gave different actions for the same observations" + ctx.seed_note());
  expect(same_bits(a1, a3), "two policies bound with the same seed act differently" + ctx.seed_note());
  // Batch == per-sample, up to single-precision rounding (networks may compute in float).
  const size_t ad = s.act.low.size(), od = s.obs.low.size();
  double worst = 0;
  for (size_t k = 0; k < 16; ++k) {
    std::vector<double> row(obs.begin() + k * od, obs.begin() + (k + 1) * od);
    auto one = actions(*p, s, row, false);
    for (size_t j = 0; j < ad; ++j) {
      double range = std::max(1e-12, s.act.high[j] - s.act.low[j]), d = std::fabs(one[j] - a1[k * ad + j]) / range;
      worst = std::max(worst, d);
      expect(d <= 1e-5, "row " + std::to_string(k) + ": action[" + std::to_string(j) + "] is " + fmt(one[j]) + " alone but " +
                            fmt(a1[k * ad + j]) + " in a batch" + ctx.seed_note());
    }
  }
  if (worst > 0) ctx.note = "batch and per-sample actions differ by rounding only (up to " + fmt(worst) + " of the action range)";
  // After learning, still deterministic; and learning itself is seeded.
  Rng rp = ctx.rng("policy.determinism.train"), rq = rp;
  train(*p, s, rp, 200, 8);
  train(*q, s, rq, 200, 8);
  auto b1 = actions(*p, s, obs, false), b2 = actions(*p, s, obs, false), b3 = actions(*q, s, obs, false);
  expect(same_bits(b1, b2), "after training, act with exploration off is not deterministic" + ctx.seed_note());
  expect(same_bits(b1, b3), "two policies with the same seed, data and updates diverge: learning is not seeded" + ctx.seed_note());
}

void check_policy_bounds(Context& ctx) {
  PolicySetup s = policy_setup(ctx);
  Rng r = ctx.rng("policy.bounds");
  auto p = s.make(ctx, r.next());
  hlr_box o = s.obs.view();
  std::vector<double> obs;
  random_rows(r, o, 64, obs);
  for (size_t k = 48; k < 64; ++k)  // rows at the corners of the observation box
    for (size_t i = 0; i < o.dim; ++i)
      if (std::isfinite(o.low[i]) && std::isfinite(o.high[i])) obs[k * o.dim + i] = r.next() % 2 ? o.high[i] : o.low[i];
  auto verify = [&](const char* when) {
    for (bool explore : {false, true}) {
      auto a = actions(*p, s, obs, explore);
      for (size_t k = 0; k < a.size(); ++k) {
        size_t j = k % s.act.low.size();
        double lo = s.act.low[j], hi = s.act.high[j];
        expect(std::isfinite(a[k]) && a[k] >= lo - 1e-9 && a[k] <= hi + 1e-9,
               std::string(when) + ", explore " + (explore ? "on" : "off") + ": action[" + std::to_string(j) + "] = " + fmt(a[k]) +
                   " outside [" + fmt(lo) + ", " + fmt(hi) + "] for row " + std::to_string(k / s.act.low.size()) + ctx.seed_note());
      }
    }
  };
  verify("untrained");
  train(*p, s, r, 300, 16);
  verify("after training");
}

std::vector<uint8_t> policy_save(Policy& p, uint32_t flags) {
  uint64_t size = 0;
  hlr_status st = p.api()->save(p.self(), flags, nullptr, 0, &size);
  expect(st == HLR_ERR_BUFFER_TOO_SMALL, "save(NULL, 0) returned " + status_text(st) + " (expected HLR_ERR_BUFFER_TOO_SMALL and the size)");
  expect(size > 0, "save announced a size of 0");
  return p.save(flags);
}

void check_policy_save_load(Context& ctx) {
  PolicySetup s = policy_setup(ctx);
  Rng r = ctx.rng("policy.save_load");
  auto p = s.make(ctx, r.next());
  train(*p, s, r, 300, 12);
  hlr_box o = s.obs.view();
  std::vector<double> obs;
  random_rows(r, o, 16, obs);
  for (uint32_t flags : {0u, uint32_t(HLR_POLICY_SAVE_REPLAY)}) {
    std::string f = flags ? "with the replay buffer" : "without the replay buffer";
    std::vector<uint8_t> blob = policy_save(*p, flags);
    auto q = s.make(ctx, r.next());  // a different seed: everything must come from the blob
    q->load(blob);
    expect(same_bits(actions(*p, s, obs, false), actions(*q, s, obs, false)),
           "after load (" + f + ") the policy acts differently from the one saved" + ctx.seed_note());
    std::vector<uint8_t> again = q->save(flags);
    expect(again == blob, "re-saving after load (" + f + ") gives a different blob (" + std::to_string(again.size()) + " vs " +
                              std::to_string(blob.size()) + " bytes)" + ctx.seed_note());
    if (flags & HLR_POLICY_SAVE_REPLAY) {
      // The full learner state: training on from the copy matches training on from the original.
      Rng t1 = ctx.rng("policy.save_load.resume"), t2 = t1;
      auto p2 = s.make(ctx, 1);
      p2->load(blob);
      train(*p2, s, t1, 64, 6);
      train(*q, s, t2, 64, 6);
      expect(same_bits(actions(*p2, s, obs, false), actions(*q, s, obs, false)),
             "two copies loaded from one blob diverge under the same training: the blob misses learner state" + ctx.seed_note());
    }
  }
}

// Empty, truncated and random blobs must be rejected and leave the instance unchanged.
template <class Load, class Probe>
void check_bad_blobs(Context& ctx, const std::vector<uint8_t>& blob, Load load, Probe probe, bool random_required,
                     std::vector<std::string>& notes) {
  Rng r = ctx.rng("bad_blobs");
  std::vector<double> before = probe();
  std::vector<uint8_t> junk(blob.size()), small(64);
  for (auto& x : junk) x = static_cast<uint8_t>(r.next());
  for (auto& x : small) x = static_cast<uint8_t>(r.next());
  std::vector<uint8_t> flipped = blob;  // a valid header, garbage after it
  for (size_t i = std::min<size_t>(16, blob.size()); i < flipped.size(); ++i) flipped[i] = static_cast<uint8_t>(r.next());
  uint8_t one = 0;
  struct Bad {
    const uint8_t* p;
    uint64_t n;
    std::string what;
    int required;  // 1 = must reject, 2 = must reject if random_required, 0 = should
  };
  std::vector<Bad> bads = {{&one, 0, "an empty blob", 1},
                           {blob.data(), 1, "a 1-byte prefix", 1},
                           {blob.data(), std::min<uint64_t>(8, blob.size() - 1), "an 8-byte prefix", 1},
                           {blob.data(), blob.size() / 2, "a blob cut in half", 1},
                           {blob.data(), blob.size() - 1, "a blob missing its last byte", 1},
                           {junk.data(), junk.size(), "random bytes of the right size", 2},
                           {small.data(), small.size(), "64 random bytes", 2},
                           {flipped.data(), flipped.size(), "a valid header followed by random bytes", 0}};
  for (const Bad& b : bads) {
    hlr_status st = load(b.p, b.n);
    bool must = b.required == 1 || (b.required == 2 && random_required);
    if (st == HLR_OK) {
      if (must) fail("load accepted " + b.what + " (" + std::to_string(b.n) + " bytes); it must fail with HLR_ERR_CORRUPT" + ctx.seed_note());
      notes.push_back("load accepted " + b.what);
      expect(load(blob.data(), blob.size()) == HLR_OK, "reloading the good blob failed");
      continue;
    }
    if (st != HLR_ERR_CORRUPT) notes.push_back(b.what + " gave " + status_text(st) + " instead of HLR_ERR_CORRUPT");
    expect(same_bits(probe(), before), "the rejected load of " + b.what + " changed the instance (a failed load must leave it unchanged)" +
                                           ctx.seed_note());
  }
}

void check_policy_bad_blobs(Context& ctx) {
  PolicySetup s = policy_setup(ctx);
  Rng r = ctx.rng("policy.bad_blobs");
  auto p = s.make(ctx, r.next());
  train(*p, s, r, 200, 8);
  std::vector<uint8_t> blob = p->save(0);
  auto q = s.make(ctx, r.next());
  q->load(blob);
  hlr_box o = s.obs.view();
  std::vector<double> obs;
  random_rows(r, o, 8, obs);
  std::vector<std::string> notes;
  check_bad_blobs(
      ctx, blob, [&](const uint8_t* b, uint64_t n) { return q->api()->load(q->self(), b, n); },
      [&] { return actions(*q, s, obs, false); }, true, notes);
  if (!notes.empty()) {
    std::string all;
    for (auto& n : notes) all += (all.empty() ? "" : "; ") + n;
    warn(all);
  }
}

// ------------------------------------------------------------------------------ planner

struct PlannerSetup {
  uint32_t inputs = 6, options = 3;
  std::unique_ptr<Planner> make(Context& ctx, uint64_t seed) {
    return std::make_unique<Planner>(*ctx.record, ctx.opt.config, default_host(), inputs, options, seed);
  }
};

void random_preds(Rng& r, uint32_t rows, uint32_t inputs, std::vector<double>& out) {
  out.resize(size_t(rows) * inputs);
  for (size_t k = 0; k < out.size(); ++k) {
    uint64_t pick = r.next() % 4;
    out[k] = pick == 0 ? 0.0 : pick == 1 ? 1.0 : r.uniform();  // truth values, many of them crisp
  }
}

std::vector<double> logits(Planner& p, const std::vector<double>& preds, bool train, uint64_t noise) {
  uint32_t rows = static_cast<uint32_t>(preds.size() / p.inputs());
  std::vector<double> out(size_t(rows) * p.options());
  p.forward(rows, preds.data(), train, noise, out.data());
  for (size_t k = 0; k < out.size(); ++k)
    expect(std::isfinite(out[k]), std::string(train ? "train" : "eval") + " forward: logit " + std::to_string(k % p.options()) +
                                      " of row " + std::to_string(k / p.options()) + " is " + fmt(out[k]));
  return out;
}

void check_planner_params(Context& ctx) {
  PlannerSetup s;
  auto p = s.make(ctx, ctx.rng("planner.params").next());
  hlr_planner_params a = p->params(), b = p->params();
  expect(a.count == b.count, "params() returns a different count on each call");
  if (a.count > 0) {  // count 0: a fixed planner, nothing to train
    expect(a.params && a.grads, "params or grads pointer is NULL");
    expect(a.params != a.grads, "params and grads are the same buffer");
    expect(a.params == b.params && a.grads == b.grads, "params() returns different buffers on each call");
  }
  for (uint64_t i = 0; i < a.count; ++i) expect(std::isfinite(a.params[i]), "parameter " + std::to_string(i) + " is " + fmt(a.params[i]));
  // The schedule advances and restarts with finite values.
  for (auto [ev, ok] : {std::pair{HLR_SCHEDULE_EPOCH, true}, std::pair{HLR_SCHEDULE_EPOCH, false}, std::pair{HLR_SCHEDULE_RESTART, false}}) {
    hlr_planner_schedule sc = p->schedule(ev, ok);
    expect(std::isfinite(sc.temperature) && std::isfinite(sc.noise) && std::isfinite(sc.dropout),
           "schedule event " + std::to_string(ev) + " gave non-finite values");
  }
  expect(p->api()->schedule(p->self(), HLR_SCHEDULE_EPOCH, 0, nullptr) == HLR_OK, "schedule with out = NULL failed");
}

void check_planner_logits(Context& ctx) {
  PlannerSetup s;
  Rng r = ctx.rng("planner.logits");
  uint64_t seed = r.next(), noise = r.next();
  auto p = s.make(ctx, seed), q = s.make(ctx, seed);
  std::vector<double> preds;
  random_preds(r, 12, s.inputs, preds);
  auto e1 = logits(*p, preds, false, 0), e2 = logits(*p, preds, false, 99), e3 = logits(*q, preds, false, 0);
  expect(same_bits(e1, e2), "eval forward is not deterministic (or depends on noise_seed)" + ctx.seed_note());
  expect(same_bits(e1, e3), "two planners bound with the same seed give different logits" + ctx.seed_note());
  for (size_t k = 0; k < 12; ++k) {
    std::vector<double> row(preds.begin() + k * s.inputs, preds.begin() + (k + 1) * s.inputs);
    auto one = logits(*p, row, false, 0);
    for (uint32_t j = 0; j < s.options; ++j)
      expect(close(one[j], e1[k * s.options + j]), "row " + std::to_string(k) + ": eval logit " + std::to_string(j) + " is " + fmt(one[j]) +
                                                        " alone but " + fmt(e1[k * s.options + j]) + " in a batch" + ctx.seed_note());
  }
  auto t1 = logits(*p, preds, true, noise), t2 = logits(*p, preds, true, noise);
  expect(same_bits(t1, t2), "train forward with the same noise seed is not reproducible" + ctx.seed_note());
  // Eval after a train forward is unchanged (train mode keeps no state that leaks into eval).
  expect(same_bits(logits(*p, preds, false, 0), e1), "eval logits changed after a train forward" + ctx.seed_note());
}

void check_planner_gradient(Context& ctx) {
  PlannerSetup s;
  Rng r = ctx.rng("planner.gradient");
  auto p = s.make(ctx, r.next());
  const uint32_t rows = 4;
  const uint64_t noise = r.next();
  std::vector<double> preds, w(size_t(rows) * s.options), out(w.size());
  random_preds(r, rows, s.inputs, preds);
  for (auto& x : w) x = r.uniform(-1, 1);
  hlr_planner_params pp = p->params();
  if (pp.count == 0) skip("the planner has no parameters (a fixed planner: nothing to differentiate)");
  // Loss = sum(w * logits) in train mode with a fixed noise seed: a smooth function of the parameters.
  auto loss = [&] {
    p->forward(rows, preds.data(), true, noise, out.data());
    double l = 0;
    for (size_t k = 0; k < w.size(); ++k) l += w[k] * out[k];
    return l;
  };
  std::fill(pp.grads, pp.grads + pp.count, 0.0);
  loss();
  p->backward(w.data());
  std::vector<double> g(pp.grads, pp.grads + pp.count);
  for (uint64_t i = 0; i < pp.count; ++i) expect(std::isfinite(g[i]), "gradient " + std::to_string(i) + " is " + fmt(g[i]));
  // Central differences on up to 64 parameters.
  std::vector<uint64_t> idx;
  if (pp.count <= 64) {
    for (uint64_t i = 0; i < pp.count; ++i) idx.push_back(i);
  } else {
    std::set<uint64_t> pick;
    while (pick.size() < 64) pick.insert(r.next() % pp.count);
    idx.assign(pick.begin(), pick.end());
  }
  size_t bad = 0, nonzero = 0;
  double worst = 0;
  std::string worst_text;
  for (uint64_t i : idx) {
    double x = pp.params[i], h = 1e-5 * std::max(1.0, std::fabs(x));
    pp.params[i] = x + h;
    double lp = loss();
    pp.params[i] = x - h;
    double lm = loss();
    pp.params[i] = x;
    double fd = (lp - lm) / (2 * h);
    double err = std::fabs(fd - g[i]), scale = std::max({std::fabs(fd), std::fabs(g[i]), 1e-3});
    if (std::fabs(g[i]) > 1e-10 || std::fabs(fd) > 1e-10) ++nonzero;
    if (err > 1e-5 + 2e-3 * scale) {
      ++bad;
      if (err / scale > worst) {
        worst = err / scale;
        worst_text = "parameter " + std::to_string(i) + ": backward " + fmt(g[i]) + ", finite difference " + fmt(fd);
      }
    }
  }
  // A few kinks (ReLU, hard gates) may sit between x - h and x + h; a wrong gradient misses most.
  if (bad > std::max<size_t>(1, idx.size() / 10))
    fail(std::to_string(bad) + " of " + std::to_string(idx.size()) + " gradients disagree with central differences; worst " +
         worst_text + ctx.seed_note());
  expect(nonzero > 0, "every checked gradient is zero (the loss does not depend on the parameters?)" + ctx.seed_note());
  // backward accumulates: a second forward / backward without zeroing doubles the gradient.
  loss();
  p->backward(w.data());
  for (uint64_t i = 0; i < pp.count; ++i)
    expect(std::fabs(pp.grads[i] - 2 * g[i]) <= 1e-9 * std::max(1.0, std::fabs(g[i])),
           "backward does not accumulate: gradient " + std::to_string(i) + " is " + fmt(pp.grads[i]) + " after two passes, expected " +
               fmt(2 * g[i]) + ctx.seed_note());
  std::string note = bad ? std::to_string(bad) + " of " + std::to_string(idx.size()) + " gradients off (kinks?); worst " + worst_text : "";
  if (!note.empty()) warn(note);
}

void check_planner_explain(Context& ctx) {
  PlannerSetup s;
  auto p = s.make(ctx, ctx.rng("planner.explain").next());
  static const std::regex ref("p([0-9]+)");
  for (uint32_t o = 0; o < s.options; ++o) {
    PlannerExplanation e = p->explain(o);  // checks indices < inputs
    std::set<uint32_t> seen(e.indices.begin(), e.indices.end());
    expect(seen.size() == e.indices.size(), "explain(" + std::to_string(o) + ") lists an input twice");
    for (auto it = std::sregex_iterator(e.formula.begin(), e.formula.end(), ref); it != std::sregex_iterator(); ++it) {
      unsigned long i = std::stoul((*it)[1].str());
      expect(i < s.inputs, "explain(" + std::to_string(o) + ") formula '" + e.formula + "' names p" + std::to_string(i) +
                               ", but there are " + std::to_string(s.inputs) + " inputs");
    }
    // Small buffers are never overrun.
    char formula[16];
    std::memset(formula, 0x5A, sizeof formula);
    uint32_t idx[4] = {0xdeadbeef, 0xdeadbeef, 0xdeadbeef, 0xdeadbeef}, count = 0;
    uint64_t fsize = 0;
    p->api()->explain(p->self(), o, idx, 1, &count, formula, 2, &fsize);
    for (int k = 1; k < 4; ++k) expect(idx[k] == 0xdeadbeef, "explain wrote past an index buffer of capacity 1");
    for (int k = 2; k < 16; ++k) expect(formula[k] == 0x5A, "explain wrote past a formula buffer of capacity 2");
    expect(count == e.indices.size(), "explain reports a different count with a small buffer");
  }
  uint32_t count = 0;
  uint64_t fsize = 0;
  expect(p->api()->explain(p->self(), s.options, nullptr, 0, &count, nullptr, 0, &fsize) != HLR_OK,
         "explain(" + std::to_string(s.options) + ") past the last option returned HLR_OK");
}

void check_planner_save_load(Context& ctx) {
  PlannerSetup s;
  Rng r = ctx.rng("planner.save_load");
  auto p = s.make(ctx, r.next());
  // Move it away from its initial state, as training would.
  hlr_planner_params pp = p->params();
  for (uint64_t i = 0; i < pp.count; ++i) pp.params[i] += 0.01 * r.normal();
  p->schedule(HLR_SCHEDULE_EPOCH, false);
  p->schedule(HLR_SCHEDULE_EPOCH, true);
  uint64_t size = 0;
  hlr_status st = p->api()->save(p->self(), nullptr, 0, &size);
  expect(st == HLR_ERR_BUFFER_TOO_SMALL && size > 0, "save(NULL, 0) returned " + status_text(st) + " with size " + std::to_string(size));
  std::vector<uint8_t> blob = p->save();
  auto q = s.make(ctx, r.next());
  q->load(blob);
  hlr_planner_params qp = q->params();
  expect(qp.count == pp.count, "after load the planner has " + std::to_string(qp.count) + " parameters, expected " + std::to_string(pp.count));
  expect(std::memcmp(qp.params, pp.params, pp.count * sizeof(double)) == 0, "after load the parameters differ" + ctx.seed_note());
  std::vector<double> preds;
  random_preds(r, 8, s.inputs, preds);
  uint64_t noise = r.next();
  expect(same_bits(logits(*p, preds, false, 0), logits(*q, preds, false, 0)), "after load the eval logits differ" + ctx.seed_note());
  expect(same_bits(logits(*p, preds, true, noise), logits(*q, preds, true, noise)), "after load the train logits differ" + ctx.seed_note());
  expect(q->save() == blob, "re-saving after load gives a different blob" + ctx.seed_note());
  hlr_planner_schedule a = p->schedule(HLR_SCHEDULE_EPOCH, false), b = q->schedule(HLR_SCHEDULE_EPOCH, false);
  expect(a.temperature == b.temperature && a.noise == b.noise && a.dropout == b.dropout && a.restarts == b.restarts,
         "after load the schedule differs (temperature " + fmt(a.temperature) + " vs " + fmt(b.temperature) + ")");
  std::vector<std::string> notes;
  blob = q->save();
  check_bad_blobs(
      ctx, blob, [&](const uint8_t* bytes, uint64_t n) { return q->api()->load(q->self(), bytes, n); },
      [&] {
        auto l = logits(*q, preds, false, 0);
        hlr_planner_params c = q->params();
        l.insert(l.end(), c.params, c.params + c.count);
        return l;
      },
      false, notes);
  if (!notes.empty()) {
    std::string all;
    for (auto& n : notes) all += (all.empty() ? "" : "; ") + n;
    warn(all);
  }
}

}  // namespace

void add_model_checks(std::vector<Check>& out) {
  const uint32_t G = HLR_KIND_PREDICATES, P = HLR_KIND_POLICY, L = HLR_KIND_PLANNER;
  out.push_back({"predicates.count", G, "count > 0 after bind and stable across calls and instances", check_pred_count});
  out.push_back({"predicates.describe", G, "describe() works for every index: unique ids, text, valid sources; past the end is an error", check_pred_describe});
  out.push_back({"predicates.range", G, "outputs finite and in [0, 1] for any finite input (in, at and far beyond the bounds)", check_pred_range});
  out.push_back({"predicates.batch", G, "a batch equals the per-sample results; deterministic across calls and instances", check_pred_batch});
  out.push_back({"policy.determinism", P, "act with exploration off is deterministic, batch == per-sample, learning is seeded", check_policy_determinism});
  out.push_back({"policy.bounds", P, "actions finite and within the action bounds, explore on and off, before and after training", check_policy_bounds});
  out.push_back({"policy.save_load", P, "save/load round trip acts the same, re-saves byte-identically and trains on identically", check_policy_save_load});
  out.push_back({"policy.bad_blobs", P, "empty, truncated and random blobs are rejected and leave the policy unchanged", check_policy_bad_blobs});
  out.push_back({"planner.params", L, "parameter and gradient buffers present, stable, finite; schedule events give finite values", check_planner_params});
  out.push_back({"planner.logits", L, "finite logits; eval deterministic and batch == per-sample; train reproducible per noise seed", check_planner_logits});
  out.push_back({"planner.gradient", L, "backward matches central finite differences (train mode, fixed noise seed) and accumulates", check_planner_gradient});
  out.push_back({"planner.explain", L, "explain() gives valid, distinct indices and a formula over existing inputs; no overruns", check_planner_explain});
  out.push_back({"planner.save_load", L, "save/load round trip: same parameters, logits, schedule, re-save; bad blobs rejected", check_planner_save_load});
}

}  // namespace hilorl::conformance
