// PPO on volley trajectories (Schulman et al. 2017), readable top to bottom.
#include "hilorl/core/ppo.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace hilorl {

PpoParams PpoParams::from(const nlohmann::json& j) {
  PpoParams p;
  p.clip = j["clip"];
  p.value_clip = j["value_clip"];
  p.gamma = j["gamma"];
  p.lambda = j["lambda"];
  p.entropy = j["entropy"];
  p.value_coef = j["value_coef"];
  p.epochs = j["epochs"];
  p.minibatch = j["minibatch"];
  p.common_noise = j["ratio"] == "common_noise";
  return p;
}

PpoStats ppo_update(Hierarchy& h, const std::vector<Episode>& episodes, const PpoParams& p, Rng& rng) {
  const uint32_t np = h.predicate_count(), no = h.option_count();
  Planner& planner = *h.master().planner;

  // 1. Flatten the volleys; values of every decision state and of each truncated episode's end.
  std::vector<double> P, final_P;
  std::vector<uint32_t> option, available, episode_end;  // episode_end[e] = index one past episode e's last volley
  std::vector<double> old_logp, reward;
  for (const auto& ep : episodes) {
    for (const auto& v : ep.volleys) {
      P.insert(P.end(), v.preds.begin(), v.preds.end());
      option.push_back(v.option);
      available.insert(available.end(), v.available.begin(), v.available.end());
      old_logp.push_back(v.logp);
      reward.push_back(v.reward);
    }
    episode_end.push_back(static_cast<uint32_t>(option.size()));
    final_P.insert(final_P.end(), ep.final_preds.begin(), ep.final_preds.end());
  }
  const uint32_t n = static_cast<uint32_t>(option.size());
  PpoStats stats;
  stats.samples = n;
  if (n == 0) return stats;
  const double* v0 = h.critic.forward(P.data(), static_cast<int>(n));
  std::vector<double> value(v0, v0 + n);
  const double* v1 = h.critic.forward(final_P.data(), static_cast<int>(episodes.size()));
  std::vector<double> final_value(v1, v1 + episodes.size());

  // 2. GAE(gamma, lambda) per episode, in volley time; a truncated episode bootstraps.
  std::vector<double> adv(n), ret(n);
  uint32_t start = 0;
  for (size_t e = 0; e < episodes.size(); ++e) {
    double gae = 0;
    for (uint32_t t = episode_end[e]; t-- > start;) {
      bool last = t + 1 == episode_end[e];
      double next_v = last ? (episodes[e].terminated ? 0.0 : final_value[e]) : value[t + 1];
      double delta = reward[t] + p.gamma * next_v - value[t];
      gae = delta + p.gamma * p.lambda * gae;
      adv[t] = gae;
      ret[t] = gae + value[t];
    }
    start = episode_end[e];
  }
  double mean = std::accumulate(adv.begin(), adv.end(), 0.0) / n, var = 0;
  for (double a : adv) var += (a - mean) * (a - mean);
  double sd = std::sqrt(var / n) + 1e-8;
  for (double& a : adv) a = (a - mean) / sd;

  // 3. Epochs of shuffled minibatches.
  hlr_planner_params pp = planner.params();
  const uint32_t mb_max = std::min(p.minibatch, n);
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::vector<double> mbP(size_t(mb_max) * np), logits(size_t(mb_max) * no), dlogits(size_t(mb_max) * no), dv(mb_max);
  // The training model is stochastic (the DLM's Gumbel noise and dropout): the ratio compares
  // the collection-time parameters with the current ones under the same noise draw, so that it
  // is exactly 1 before the first step and clipping measures the update, not the noise.
  std::vector<double> collected_params, old_logits;
  if (p.common_noise) collected_params.assign(pp.params, pp.params + pp.count), old_logits.resize(logits.size());
  auto log_prob = [&](double* z, uint32_t i) {  // z: one row of logits, becomes probabilities
    mask_unavailable(z, &available[size_t(i) * no], no);  // the choice was among these
    softmax(z, no);
    return std::log(std::max(z[option[i]], 1e-300));
  };
  uint32_t updates = 0;
  for (uint32_t epoch = 0; epoch < p.epochs; ++epoch) {
    for (uint32_t i = n - 1; i > 0; --i) std::swap(order[i], order[rng.next() % (i + 1)]);
    for (uint32_t s = 0; s < n; s += mb_max) {
      const uint32_t m = std::min(mb_max, n - s);
      for (uint32_t k = 0; k < m; ++k) std::copy_n(&P[size_t(order[s + k]) * np], np, &mbP[size_t(k) * np]);

      // Policy: clipped surrogate and entropy bonus; d loss / d logits by hand.
      const uint64_t noise = rng.next();
      if (p.common_noise) {
        std::swap_ranges(pp.params, pp.params + pp.count, collected_params.begin());
        planner.forward(m, mbP.data(), true, noise, old_logits.data());
        std::swap_ranges(pp.params, pp.params + pp.count, collected_params.begin());
      }
      planner.forward(m, mbP.data(), true, noise, logits.data());  // the forward backward() uses
      double pl = 0, ent = 0, kl = 0, clipped = 0;
      for (uint32_t k = 0; k < m; ++k) {
        const uint32_t i = order[s + k], a = option[i];
        double* z = &logits[size_t(k) * no];
        double* dz = &dlogits[size_t(k) * no];
        const double logp = log_prob(z, i);  // z now holds probabilities
        const double logp_old = p.common_noise ? log_prob(&old_logits[size_t(k) * no], i) : old_logp[i];
        double H = 0;
        for (uint32_t c = 0; c < no; ++c) H -= z[c] > 0 ? z[c] * std::log(z[c]) : 0.0;
        double ratio = std::exp(logp - logp_old), A = adv[i];
        double unclipped = ratio * A, clipped_term = std::clamp(ratio, 1 - p.clip, 1 + p.clip) * A;
        bool active = unclipped <= clipped_term;  // the min picks the unclipped term: gradient flows
        pl += -std::min(unclipped, clipped_term);
        ent += H;
        kl += logp_old - logp;
        clipped += std::abs(ratio - 1) > p.clip;
        double dlogp = active ? -ratio * A : 0.0;
        for (uint32_t c = 0; c < no; ++c) {
          double pc = z[c], logpc = std::log(std::max(pc, 1e-300));
          double d_logp = ((c == a) - pc) * dlogp;
          double d_ent = -pc * (logpc + H);  // dH/dz_c
          dz[c] = (d_logp - p.entropy * d_ent) / m;
        }
      }
      std::fill(pp.grads, pp.grads + pp.count, 0.0);
      planner.backward(dlogits.data());
      h.planner_opt.step(pp.params, pp.grads);

      // Value: clipped squared error around the collection-time value.
      const double* v = h.critic.forward(mbP.data(), static_cast<int>(m));
      double vl = 0;
      for (uint32_t k = 0; k < m; ++k) {
        const uint32_t i = order[s + k];
        double vc = value[i] + std::clamp(v[k] - value[i], -p.value_clip, p.value_clip);
        double e1 = v[k] - ret[i], e2 = vc - ret[i];
        bool use_unclipped = e1 * e1 >= e2 * e2;
        vl += 0.5 * std::max(e1 * e1, e2 * e2);
        bool in_range = std::abs(v[k] - value[i]) < p.value_clip;
        dv[k] = p.value_coef * (use_unclipped ? e1 : (in_range ? e2 : 0.0)) / m;
      }
      h.critic.zero_grad();
      h.critic.backward(dv.data(), nullptr);
      h.critic_opt.step(h.critic.params(), h.critic.grads());

      stats.policy_loss += pl / m;
      stats.value_loss += vl / m;
      stats.entropy += ent / m;
      stats.approx_kl += kl / m;
      stats.clip_fraction += clipped / m;
      ++updates;
    }
  }
  if (updates) {
    stats.policy_loss /= updates;
    stats.value_loss /= updates;
    stats.entropy /= updates;
    stats.approx_kl /= updates;
    stats.clip_fraction /= updates;
  }
  return stats;
}

}  // namespace hilorl
