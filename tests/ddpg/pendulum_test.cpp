// Learning: TD3 swings up Pendulum-v1 to a mean return >= -250 within 20,000 steps on each of
// three seeds (RL Zoo's tuned TD3 reaches about -196 +- 119 at 20k steps).
#include <gtest/gtest.h>

#include <cstdlib>

#include "harness.hpp"

namespace {

// RL Zoo's Pendulum TD3 settings (gamma 0.98, noise 0.1, lr 1e-3, buffer 200k) with a shorter
// random warm-up and smaller networks, so three seeds fit in a CI run.
const char* kConfig = R"({"actor_hidden": [64, 64], "critic_hidden": [64, 64], "gamma": 0.98,
  "batch_size": 128, "warmup_steps": 1000, "buffer_size": 20000})";

class PendulumLearns : public ::testing::TestWithParam<uint64_t> {};

TEST_P(PendulumLearns, ReachesMinus250Within20kSteps) {
  harness::Env env("env.pendulum");
  const uint64_t seed = GetParam();
  harness::Policy pol(env, kConfig, seed);
  harness::Eval before = harness::evaluate(env, pol, 10, 1000000);
  harness::train(env, pol, 20000, seed * 1000);
  harness::Eval after = harness::evaluate(env, pol, 10, 1000000);
  std::printf("seed %llu: mean return %.1f -> %.1f\n", static_cast<unsigned long long>(seed), before.mean_return,
              after.mean_return);
  EXPECT_GE(after.mean_return, -250.0);
  EXPECT_LT(before.mean_return, -700.0);  // the untrained policy does not swing up
}

INSTANTIATE_TEST_SUITE_P(Seeds, PendulumLearns, ::testing::Values(1, 2, 3));

}  // namespace
