#include "hilorl/core/episode_loop.hpp"

namespace hilorl {

PolicyRun run_episode(Environment& env, const Actor& actor, std::vector<double>& obs, const Acting& acting) {
  PolicyRun run;
  std::vector<double> act(env.spec().action.dim), next(obs.size());
  while (!run.done && !run.ended && run.steps < acting.max_steps) {
    actor(obs.data(), act.data());
    StepView step{obs.data(), act.data(), next.data(), env.step(act.data(), next.data())};
    ++run.steps;
    run.ret += step.result.reward;
    if (acting.skill) {
      uint32_t done = 0;
      env.skill_status(*acting.skill, &step.skill_reward, &done);
      run.done = step.skill_done = done != 0;
    }
    run.terminated = step.result.terminated;
    run.ended = step.result.terminated || step.result.truncated;
    if (acting.on_step) acting.on_step(step);
    std::swap(obs, next);
  }
  return run;
}

PolicyRun run_policy(Environment& env, Policy& policy, std::vector<double>& obs, const Acting& acting) {
  return run_episode(env, [&](const double* o, double* a) { policy.act(1, o, acting.explore, a); }, obs, acting);
}

PolicyRun run_option(Environment& env, Policy& policy, uint32_t skill, std::vector<double>& obs) {
  Acting acting;
  acting.skill = skill;
  policy.episode_start();
  return run_policy(env, policy, obs, acting);
}

}  // namespace hilorl
