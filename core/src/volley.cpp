#include "hilorl/core/volley.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

#include "hilorl/core/rng.hpp"
#include "hilorl/core/seed_streams.hpp"

namespace hilorl {

double softmax(double* x, uint32_t n) {
  double mx = *std::max_element(x, x + n), sum = 0;
  for (uint32_t i = 0; i < n; ++i) sum += (x[i] = std::exp(x[i] - mx));
  for (uint32_t i = 0; i < n; ++i) x[i] /= sum;
  return mx + std::log(sum);
}

void mask_unavailable(double* logits, const uint32_t* available, uint32_t n) {
  for (uint32_t c = 0; c < n; ++c)
    if (!available[c]) logits[c] = -std::numeric_limits<double>::infinity();
}

VolleyParams VolleyParams::from(const nlohmann::json& cfg) {
  const nlohmann::json& joint = cfg["joint"];
  return VolleyParams{.volley = cfg["volley"],
                      .ends_at_done = cfg["volley_ends_at_done"],
                      .alpha = joint["alpha"],
                      .explore = joint["explore"],
                      .skill_reward = joint["option_reward"] == "skill+env"};
}

namespace {

double critic_value(Hierarchy& h, const double* preds) { return h.critic.forward(preds, 1)[0]; }

}  // namespace

Episode run_volley_episode(Hierarchy& h, Worker& w, uint64_t seed, VolleyMode mode, const VolleyParams& p,
                           const VolleyHooks* hooks) {
  const uint32_t od = h.obs_dim(), ad = h.act_dim(), np = h.predicate_count(), no = h.option_count();
  const bool train_planner = mode != VolleyMode::evaluate, joint = mode == VolleyMode::joint;
  Rng rng(Rng::derive(seed, stream::kDecisions));
  std::vector<double> obs(od), next(od), act(ad), preds(np), next_preds(np), probs(no);
  std::vector<uint32_t> available(no);
  Episode ep;
  ep.option_steps.assign(no, 0);
  w.env->reset(seed, obs.data());
  for (auto& o : w.options) o->episode_start();
  w.predicates(obs.data(), preds.data());
  bool done = false;
  uint64_t decision = 0;
  // The planner's choice at P0 among the available options (`available`, for the current
  // state): sampled from the training model, or argmax of the evaluation model.
  auto choose = [&](const double* P, double* logp) {
    w.planner->forward(1, P, train_planner, Rng::derive(seed, stream::kDecisionNoise + decision++), probs.data());
    mask_unavailable(probs.data(), available.data(), no);
    softmax(probs.data(), no);
    uint32_t c = 0;
    if (train_planner) {
      double u = rng.uniform(), acc = 0;
      for (c = 0; c + 1 < no; ++c)
        if ((acc += probs[c]) > u) break;
    } else {
      c = static_cast<uint32_t>(std::max_element(probs.begin(), probs.end()) - probs.begin());
    }
    if (logp) *logp = std::log(std::max(probs[c], 1e-300));
    return c;
  };
  while (!done) {
    Volley v;
    v.preds = preds;
    w.env->skill_available(available.data());
    v.available = available;
    v.option = choose(preds.data(), &v.logp);
    if (hooks && hooks->decide) {
      const uint32_t c = hooks->decide(preds.data(), available.data(), v.option);
      if (c < no && available[c]) v.option = c;  // an option starts only inside its initiation set
    }
    Policy& option = *w.options[v.option];
    // The critic is shared; only joint mode (one worker) reads it during the rollout. PPO computes
    // the values of collected volleys afterwards, in one batch.
    double w_prev = joint ? critic_value(h, preds.data()) : 0.0;
    bool option_done = false;
    for (uint32_t j = 0; j < p.volley && !done && !option_done; ++j) {
      option.act(1, obs.data(), joint && p.explore, act.data());
      hlr_step_result r = w.env->step(act.data(), next.data());
      w.predicates(next.data(), next_preds.data());
      v.reward += r.reward;
      ++v.steps;
      ++ep.length;
      ++ep.option_steps[v.option];
      ep.ret += r.reward;
      done = r.terminated || r.truncated;
      // The option's own skill: its shaped reward (joint training) and its done (termination).
      double shaped = 0;
      uint32_t skill_done = 0;
      if ((joint && p.skill_reward) || p.ends_at_done) w.env->skill_status(v.option, &shaped, &skill_done);
      if (joint) {
        // Eq. (4): reward the option for reaching a state where the planner moves on and the
        // value has risen (its sub-task is done).
        double w_next = critic_value(h, next_preds.data());
        w.env->skill_available(available.data());
        uint32_t next_choice = choose(next_preds.data(), nullptr);
        double R = r.reward + (next_choice != v.option && w_next > w_prev ? p.alpha : 0.0);
        if (p.skill_reward) R += shaped;  // keep the option's own sub-task objective under the fine-tuning signal
        // Where the option ends at its skill's done, its episode ends there, as in pre-training:
        // bootstrapping past it would value acting on in states the planner takes over from.
        option.observe(obs.data(), act.data(), R, next.data(), r.terminated || (p.ends_at_done && skill_done));
        w_prev = w_next;
      }
      if (done) ep.terminated = r.terminated;
      option_done = p.ends_at_done && skill_done;  // the option terminates; the planner decides again
      std::swap(obs, next);
      std::swap(preds, next_preds);
    }
    ep.volleys.push_back(std::move(v));
  }
  ep.final_preds = preds;
  ep.metrics.resize(h.metric_names().size());
  w.env->metrics(ep.metrics.data());
  return ep;
}

std::vector<Episode> run_volley_episodes(Hierarchy& h, uint64_t base_seed, uint32_t count, VolleyMode mode,
                                         const VolleyParams& p, const VolleyHooks* hooks) {
  std::vector<Episode> out(count);
  // Joint mode learns online and hooks may keep per-episode state: both run on worker 0.
  const bool serial = mode == VolleyMode::joint || (hooks && hooks->decide);
  const int nw = serial ? 1 : std::min<int>(h.workers(), std::max<uint32_t>(count, 1));
  auto work = [&](int wi) {
    // Episode i always runs with seed base + i, whichever worker takes it: the result does not
    // depend on the number of workers.
    for (uint32_t i = wi; i < count; i += nw) out[i] = run_volley_episode(h, h.worker(wi), base_seed + i, mode, p, hooks);
  };
  if (nw == 1) {
    work(0);
  } else {
    std::vector<std::thread> threads;
    for (int wi = 1; wi < nw; ++wi) threads.emplace_back(work, wi);
    work(0);
    for (auto& t : threads) t.join();
  }
  return out;
}

void write_episodes(sdk::Writer& w, const std::vector<Episode>& episodes) {
  w.put<uint64_t>(episodes.size());
  for (const Episode& e : episodes) {
    w.put<uint64_t>(e.volleys.size());
    for (const Volley& v : e.volleys) {
      w.put_vector(v.preds);
      w.put_vector(v.available);
      w.put(v.option);
      w.put(v.logp);
      w.put(v.value);
      w.put(v.reward);
      w.put(v.steps);
    }
    w.put_vector(e.final_preds);
    w.put<uint8_t>(e.terminated);
    w.put(e.ret);
    w.put(e.length);
    w.put_vector(e.metrics);
    w.put_vector(e.option_steps);
  }
}

std::vector<Episode> read_episodes(sdk::Reader& r) {
  std::vector<Episode> out(r.get<uint64_t>());
  for (Episode& e : out) {
    e.volleys.resize(r.get<uint64_t>());
    for (Volley& v : e.volleys) {
      v.preds = r.get_vector<double>();
      v.available = r.get_vector<uint32_t>();
      v.option = r.get<uint32_t>();
      v.logp = r.get<double>();
      v.value = r.get<double>();
      v.reward = r.get<double>();
      v.steps = r.get<uint32_t>();
    }
    e.final_preds = r.get_vector<double>();
    e.terminated = r.get<uint8_t>() != 0;
    e.ret = r.get<double>();
    e.length = r.get<uint32_t>();
    e.metrics = r.get_vector<double>();
    e.option_steps = r.get_vector<uint32_t>();
  }
  return out;
}

}  // namespace hilorl
