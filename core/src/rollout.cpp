#include "hilorl/core/rollout.hpp"

#include <chrono>
#include <cmath>
#include <memory>

#include "hilorl/core/episode_loop.hpp"
#include "hilorl/core/rng.hpp"
#include "hilorl/core/seed_streams.hpp"

namespace hilorl {

RolloutReport rollout(const Registry& registry, const RolloutOptions& o) {
  const hlr_host* host = registry.host();
  Environment env(registry.get(o.env_id, HLR_KIND_ENV), o.env_config, host);
  const hlr_env_spec& spec = env.spec();
  std::unique_ptr<Policy> policy;
  if (o.policy != "random" && o.policy != "zero")
    policy = std::make_unique<Policy>(registry.get(o.policy, HLR_KIND_POLICY), o.policy_config, host,
                                      spec.observation, spec.action, o.seed);
  const uint32_t od = env.obs_dim(), ad = env.act_dim();
  std::vector<double> obs(od), metrics(spec.metric_count), metric_sum(spec.metric_count, 0.0);
  Rng rng(Rng::derive(o.seed, stream::kRolloutActions));
  const Actor actor = [&](const double* ob, double* act) {
    if (policy) {
      policy->act(1, ob, false, act);
      return;
    }
    for (uint32_t i = 0; i < ad; ++i) {
      double lo = spec.action.low[i], hi = spec.action.high[i];
      if (o.policy == "zero") act[i] = 0.0;
      else if (std::isfinite(lo) && std::isfinite(hi)) act[i] = rng.uniform(lo, hi);
      else act[i] = rng.normal();
    }
  };
  RolloutReport rep;
  auto t0 = std::chrono::steady_clock::now();
  double ret_sum = 0;
  for (uint32_t ep = 0; ep < o.episodes; ++ep) {
    env.reset(Rng::derive(o.seed, stream::kRolloutEpisodes + ep), obs.data());
    if (policy) policy->episode_start();
    const PolicyRun run = run_episode(env, actor, obs, {});
    env.metrics(metrics.data());
    for (uint32_t i = 0; i < spec.metric_count; ++i) metric_sum[i] += metrics[i];
    ret_sum += run.ret;
    rep.steps += run.steps;
  }
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rep.episodes = o.episodes;
  if (o.episodes) {
    rep.mean_return = ret_sum / o.episodes;
    rep.mean_length = static_cast<double>(rep.steps) / o.episodes;
    for (uint32_t i = 0; i < spec.metric_count; ++i) rep.metrics[spec.metric_names[i]] = metric_sum[i] / o.episodes;
  }
  rep.steps_per_second = rep.seconds > 0 ? rep.steps / rep.seconds : 0;
  return rep;
}

}  // namespace hilorl
