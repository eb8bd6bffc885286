// policy.ddpg through the C ABI (loaded by the core) and the engine directly: quick learning on env.reach,
// exact save / load, rejection of bad blobs and configs, determinism, action bounds, and no
// allocation in act / update after warm-up.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>

#include "ddpg.hpp"
#include "harness.hpp"

#include "../common/alloc_counter.hpp"

namespace {

using harness::Env;
using harness::Policy;

const char* kSmall = R"({"actor_hidden": [64, 64], "critic_hidden": [64, 64], "batch_size": 64,
  "warmup_steps": 300, "buffer_size": 5000})";

using Ddpg = ::testing::Test;

TEST_F(Ddpg, ReachLearnsInAFewThousandSteps) {
  Env env("env.reach");
  for (uint64_t seed : {1, 2, 3}) {
    Policy pol(env, kSmall, seed);
    harness::Eval before = harness::evaluate(env, pol, 30, 5000, env.spec().success_metric);
    harness::train(env, pol, 4000, 100 * seed);
    harness::Eval after = harness::evaluate(env, pol, 30, 5000, env.spec().success_metric);
    std::printf("reach seed %llu: return %.2f -> %.2f, success %.2f -> %.2f\n",
                static_cast<unsigned long long>(seed), before.mean_return, after.mean_return, before.success,
                after.success);
    EXPECT_GE(after.success, 0.9);
    EXPECT_GT(after.mean_return, -8.0);
    EXPECT_LT(before.mean_return, -20.0);
  }
}

// Train past warm-up so that every part of the state is non-trivial.
std::unique_ptr<Policy> trained(Env& env, const std::string& cfg, uint64_t seed, int steps = 500) {
  auto p = std::make_unique<Policy>(env, cfg, seed);
  harness::train(env, *p, steps, seed);
  return p;
}

std::vector<double> actions(Policy& p, const std::vector<double>& obs, uint32_t batch, bool explore) {
  std::vector<double> a(batch * 2);
  p.act(batch, obs.data(), explore, a.data());
  return a;
}

TEST_F(Ddpg, SaveLoadGivesIdenticalActionsNextUpdateAndBytes) {
  Env env("env.reach");
  for (const char* cfg : {kSmall, R"({"actor_hidden": [32], "critic_hidden": [32, 16], "batch_size": 32,
        "warmup_steps": 100, "buffer_size": 400, "twin_critics": false, "policy_delay": 1,
        "target_smoothing": false, "noise": "ou"})"}) {
    auto a = trained(env, cfg, 7);  // 500 steps: the small ring has wrapped in the second config
    std::vector<uint8_t> blob = a->save(HLR_POLICY_SAVE_REPLAY);
    Policy b(env, cfg, 999);  // a different seed: everything must come from the blob
    b.load(blob);
    EXPECT_EQ(b.save(HLR_POLICY_SAVE_REPLAY), blob);  // re-save is byte-identical

    std::vector<double> obs = {0.1, -0.2, 0.5, 0.4, -0.7, 0.3, 0.0, 0.9};
    EXPECT_EQ(actions(*a, obs, 2, 0), actions(b, obs, 2, 0));
    EXPECT_EQ(actions(*a, obs, 2, 1), actions(b, obs, 2, 1));  // noise state and RNG restored too
    const hlr_policy_stats sa = a->update(3), sb = b.update(3);
    EXPECT_EQ(sa.updates, 3u);
    EXPECT_EQ(sa.total_updates, sb.total_updates);
    EXPECT_EQ(sa.critic_loss, sb.critic_loss);
    EXPECT_EQ(sa.actor_loss, sb.actor_loss);
    EXPECT_EQ(sa.q_mean, sb.q_mean);
    EXPECT_TRUE(std::isfinite(sa.critic_loss));
    EXPECT_EQ(a->save(HLR_POLICY_SAVE_REPLAY), b.save(HLR_POLICY_SAVE_REPLAY));
  }
}

TEST_F(Ddpg, SaveWithoutReplayRestoresTheLearnerAndAnEmptyBuffer) {
  Env env("env.reach");
  auto a = trained(env, kSmall, 3);
  std::vector<uint8_t> small = a->save(0), full = a->save(HLR_POLICY_SAVE_REPLAY);
  EXPECT_LT(small.size() + 500 * 4 * 8, full.size());
  // The two-call idiom must not hand out a blob made with other flags.
  uint64_t n = 0;
  ASSERT_EQ(a->api()->save(a->self(), 0, nullptr, 0, &n), HLR_ERR_BUFFER_TOO_SMALL);
  EXPECT_EQ(n, small.size());
  std::vector<uint8_t> big(full.size() + 10);
  ASSERT_EQ(a->api()->save(a->self(), HLR_POLICY_SAVE_REPLAY, big.data(), big.size(), &n), HLR_OK);
  EXPECT_EQ(n, full.size());
  EXPECT_TRUE(std::equal(full.begin(), full.end(), big.begin()));
  Policy b(env, kSmall, 3);
  b.load(small);
  EXPECT_EQ(b.save(0), small);
  std::vector<double> obs = {0.3, 0.3, -0.3, -0.3};
  EXPECT_EQ(actions(*a, obs, 1, 0), actions(b, obs, 1, 0));
  const hlr_policy_stats st = b.update(1);
  EXPECT_EQ(st.updates, 0u);  // the buffer is empty until new transitions arrive
}

TEST_F(Ddpg, RejectsCorruptedTruncatedAndForeignBlobsAndStaysUnchanged) {
  Env env("env.reach");
  auto a = trained(env, kSmall, 5, 400);
  const std::vector<uint8_t> blob = a->save(HLR_POLICY_SAVE_REPLAY);
  const std::vector<uint8_t> before = a->save(HLR_POLICY_SAVE_REPLAY);
  auto rejected = [&](const std::vector<uint8_t>& bad, const char* needle) {
    hlr_status s = a->api()->load(a->self(), bad.empty() ? nullptr : bad.data(), bad.size());
    EXPECT_EQ(s, HLR_ERR_CORRUPT);
    EXPECT_NE(hilorl_test::last_error(*a).find(needle), std::string::npos) << hilorl_test::last_error(*a);
  };
  rejected({}, "empty");
  for (size_t cut : {size_t(1), size_t(15), size_t(64), blob.size() / 2, blob.size() - 1})
    rejected(std::vector<uint8_t>(blob.begin(), blob.begin() + cut), "");
  for (size_t pos : {size_t(5), size_t(40), size_t(200), blob.size() / 3, blob.size() - 20, blob.size() - 3}) {
    std::vector<uint8_t> bad = blob;
    bad[pos] ^= 0x10;
    rejected(bad, pos < 4 ? "magic" : "checksum");
  }
  std::vector<uint8_t> foreign(256);
  for (size_t i = 0; i < foreign.size(); ++i) foreign[i] = static_cast<uint8_t>(i * 37 + 11);
  rejected(foreign, "bad magic");
  // Another environment's state blob.
  std::vector<double> obs(4);
  env.reset(1, obs.data());
  uint64_t n = 0;
  env.capabilities().save_state(env.self(), nullptr, 0, &n);
  std::vector<uint8_t> env_blob(n);
  env.capabilities().save_state(env.self(), env_blob.data(), n, &n);
  rejected(env_blob, "");
  // A valid blob of a differently shaped policy names what differs.
  Policy wide(env, R"({"actor_hidden": [64, 32], "critic_hidden": [64, 64], "batch_size": 64, "buffer_size": 5000})", 1);
  rejected(wide.save(0), "actor: size[2] differs");
  // A valid blob for different spaces.
  Env pend("env.pendulum");
  Policy other(pend, kSmall, 1);
  rejected(other.save(0), "spaces differ");
  EXPECT_EQ(a->save(HLR_POLICY_SAVE_REPLAY), before);  // nothing above changed the instance
}

TEST_F(Ddpg, ConfigErrorsNameTheKey) {
  const auto failure = [](const char* config) {
    return hilorl_test::create_failure<hlr_policy_api>(harness::ddpg(), config);
  };
  hilorl_test::CreateFailure f = failure(R"({"batch_sise": 3})");
  EXPECT_EQ(f.status, HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(f.message.find("batch_sise"), std::string::npos) << f.message;
  EXPECT_NE(f.message.find("batch_size"), std::string::npos) << f.message;  // the suggestion
  f = failure(R"({"noise": "pink"})");
  EXPECT_EQ(f.status, HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(f.message.find("policy.ddpg.noise"), std::string::npos) << f.message;
  f = failure(R"({"actor_hidden": [64, 0]})");
  EXPECT_EQ(f.status, HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(f.message.find("actor_hidden[1]"), std::string::npos) << f.message;
  f = failure(R"({"gamma": 1.5})");
  EXPECT_EQ(f.status, HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(f.message.find("gamma"), std::string::npos) << f.message;
  // Every default is valid, and the defaults follow rl.md (TD3 on).
  auto d = nlohmann::json::parse(harness::ddpg().component->default_config_json);
  EXPECT_EQ(d["twin_critics"], true);
  EXPECT_EQ(d["policy_delay"], 2);
  EXPECT_EQ(d["tau"], 0.005);
  hilorl_test::Instance<hlr_policy_api> p(harness::ddpg(), "{}");
  double o[4] = {0, 0, 0, 0}, a[2];
  EXPECT_EQ(p.api()->act(p.self(), 1, o, 0, a), HLR_ERR_STATE);  // before bind
}

TEST_F(Ddpg, SameSeedSameLearnerDifferentSeedDifferent) {
  Env env("env.reach");
  auto a = trained(env, kSmall, 11, 400);
  auto b = trained(env, kSmall, 11, 400);
  auto c = trained(env, kSmall, 12, 400);
  EXPECT_EQ(a->save(HLR_POLICY_SAVE_REPLAY), b->save(HLR_POLICY_SAVE_REPLAY));
  EXPECT_NE(a->save(0), c->save(0));
  // The "seed" key overrides bind's seed.
  std::string fixed = std::string(kSmall).substr(0, std::string(kSmall).size() - 1) + R"(, "seed": 5})";
  Policy p(env, fixed, 1), q(env, fixed, 2);
  EXPECT_EQ(p.save(0), q.save(0));
}

TEST_F(Ddpg, ActionsStayInsideAsymmetricBounds) {
  const double lo[2] = {-3.0, 0.5}, hi[2] = {1.0, 0.75};
  const char* names[2] = {"a", "b"};
  const double olo[2] = {-1, -1}, ohi[2] = {1, 1};
  hlr_box obs{sizeof(hlr_box), 2, olo, ohi, names}, act{sizeof(hlr_box), 2, lo, hi, names};
  hilorl_test::Instance<hlr_policy_api> p(harness::ddpg(), R"({"actor_hidden": [16], "critic_hidden": [16],
                     "batch_size": 8, "buffer_size": 100, "warmup_steps": 0, "noise_std": 3.0})");
  ASSERT_EQ(p.api()->bind(p.self(), &obs, &act, 1), HLR_OK);
  std::vector<double> o(2 * 50), a(2 * 50);
  for (size_t i = 0; i < o.size(); ++i) o[i] = std::sin(1.7 * i) * 100;  // beyond the normaliser's clip
  for (uint32_t explore : {0u, 1u}) {
    ASSERT_EQ(p.api()->act(p.self(), 50, o.data(), explore, a.data()), HLR_OK);
    bool hit_edge = false;
    for (int j = 0; j < 50; ++j)
      for (int i = 0; i < 2; ++i) {
        EXPECT_GE(a[2 * j + i], lo[i]);
        EXPECT_LE(a[2 * j + i], hi[i]);
        hit_edge |= a[2 * j + i] == lo[i] || a[2 * j + i] == hi[i];
      }
    if (explore) {
      EXPECT_TRUE(hit_edge);
    }  // noise of 3 half-ranges must saturate somewhere
  }
  std::vector<double> a2(a.size());
  p.api()->act(p.self(), 50, o.data(), 0, a.data());
  p.api()->act(p.self(), 50, o.data(), 0, a2.data());
  EXPECT_EQ(a, a2);  // explore = 0 is deterministic
  double bad[2] = {NAN, 0};
  EXPECT_EQ(p.api()->act(p.self(), 1, bad, 0, a.data()), HLR_ERR_NUMERIC);
  EXPECT_NE(p.last_error().find("obs[0][0]"), std::string::npos);
  // Unbounded action spaces cannot be tanh-scaled: the error names the element.
  const double inf[2] = {INFINITY, INFINITY}, minf[2] = {-INFINITY, -INFINITY};
  hlr_box unb{sizeof(hlr_box), 2, minf, inf, names};
  hilorl_test::Instance<hlr_policy_api> q(harness::ddpg(), "{}");
  EXPECT_EQ(q.api()->bind(q.self(), &obs, &unb, 1), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(q.last_error().find("action[0] (a)"), std::string::npos) << q.last_error();
}

TEST_F(Ddpg, OrnsteinUhlenbeckNoiseIsCorrelatedAndResetsPerEpisode) {
  Env env("env.reach");
  auto offsets = [&](const char* noise, int n, bool restart_each) {
    Policy p(env, std::string(R"({"actor_hidden": [16], "critic_hidden": [16], "batch_size": 8,
        "buffer_size": 100, "warmup_steps": 0, "noise_std": 0.05, "noise": ")") + noise + "\"}", 3);
    std::vector<double> o = {0.1, 0.2, -0.3, 0.4}, a0(2), a(2), d;
    p.act(1, o.data(), false, a0.data());
    p.episode_start();
    for (int t = 0; t < n; ++t) {
      if (restart_each) p.episode_start();
      p.act(1, o.data(), true, a.data());
      d.push_back(a[0] - a0[0]);
    }
    return d;
  };
  auto lag1 = [](const std::vector<double>& d) {
    double m = 0, c0 = 0, c1 = 0;
    for (double x : d) m += x / d.size();
    for (size_t t = 0; t < d.size(); ++t) {
      c0 += (d[t] - m) * (d[t] - m);
      if (t) c1 += (d[t] - m) * (d[t - 1] - m);
    }
    return c1 / c0;
  };
  EXPECT_GT(lag1(offsets("ou", 2000, false)), 0.9);
  EXPECT_LT(std::abs(lag1(offsets("gaussian", 2000, false))), 0.1);
  // Right after episode_start the OU state is zero: one step of noise is sigma sqrt(dt) small.
  double worst = 0;
  for (double x : offsets("ou", 200, true)) worst = std::max(worst, std::abs(x));
  EXPECT_LT(worst, 0.05 * std::sqrt(0.01) * 5 * 2);  // 5 sigma of one step, in box units (range 2)
  for (double x : offsets("none", 50, false)) EXPECT_EQ(x, 0.0);
}

TEST_F(Ddpg, TargetsTrailTheOnlineNetworksByPolyak) {
  // With tau = 1 the targets equal the online networks after each actor update; with tau = 0 they
  // never move. Observed through the learner's blob: the next update's stats must then match.
  Env env("env.reach");
  auto frozen = trained(env, std::string(R"({"actor_hidden": [32], "critic_hidden": [32],
     "batch_size": 32, "warmup_steps": 100, "buffer_size": 1000, "tau": 0.0})"), 4, 300);
  std::vector<uint8_t> b0 = frozen->save(0);
  Policy fresh(env, R"({"actor_hidden": [32], "critic_hidden": [32], "batch_size": 32,
     "warmup_steps": 100, "buffer_size": 1000, "tau": 0.0})", 4);
  // Targets are saved right after the online network; with tau = 0 the target actor is still
  // the initial actor, so it equals a fresh instance's actor (same seed, same init).
  std::vector<uint8_t> f0 = fresh.save(0);
  auto find_net = [](const std::vector<uint8_t>& b, int which) {  // the which-th "HMLP" record
    size_t pos = 0;
    for (int k = 0; k <= which; ++k) {
      for (++pos; pos + 4 < b.size(); ++pos)
        if (b[pos] == 'H' && b[pos + 1] == 'M' && b[pos + 2] == 'L' && b[pos + 3] == 'P') break;
    }
    return pos;
  };
  size_t t0 = find_net(b0, 1), f1 = find_net(f0, 1), a0 = find_net(b0, 0), fa = find_net(f0, 0);
  size_t len = t0 - a0;
  ASSERT_GT(len, 32u * 4u);
  EXPECT_TRUE(std::equal(b0.begin() + t0, b0.begin() + t0 + len, f0.begin() + f1));  // target == init
  EXPECT_FALSE(std::equal(b0.begin() + a0, b0.begin() + a0 + len, f0.begin() + fa));  // actor trained
}

TEST(DdpgEngine, NoAllocationInActOrUpdateAfterWarmUp) {
  hilorl::sdk::Config cfg(R"({"actor_hidden": [256, 256], "critic_hidden": [256, 256], "batch_size": 256,
     "warmup_steps": 0, "buffer_size": 2000})", hilorl::ddpg::kDefaultsJson, "policy.ddpg");
  hilorl::ddpg::Ddpg d(hilorl::ddpg::Config::from(cfg));
  std::vector<double> lo(25, -1), hi(25, 1);
  std::vector<std::string> on(25, "o"), an(4, "a");
  d.bind(hilorl::sdk::Box(lo, hi, on), hilorl::sdk::Box(std::vector<double>(4, -2), std::vector<double>(4, 2), an), 1);
  std::vector<double> o(25), o2(25), a(4);
  hilorl::nn::Rng rng(3);
  for (int t = 0; t < 300; ++t) {
    for (auto& x : o) x = rng.normal();
    for (auto& x : o2) x = rng.normal();
    d.act(1, o.data(), true, a.data());
    d.observe(o.data(), a.data(), rng.normal(), o2.data(), t % 50 == 49);
  }
  d.update(2);
  g_mallocs = 0;
  g_counting = true;
  for (int t = 0; t < 5; ++t) {
    d.act(1, o.data(), true, a.data());
    d.act(1, o.data(), false, a.data());
    d.observe(o.data(), a.data(), 0.5, o2.data(), false);
    d.update(1);
  }
  g_counting = false;
  EXPECT_EQ(g_mallocs.load(), 0);
  EXPECT_EQ(d.replay_size(), 305u);
  // The counter works: saving the policy allocates its blob.
  g_counting = true;
  (void)d.save(0);
  g_counting = false;
  EXPECT_GT(g_mallocs.load(), 0);
}

}  // namespace
