// A reduced Fetch pick_place pipeline (small budgets, Bullet) learns: the trained hierarchy
// succeeds far more often than a planner that picks uniformly among the same options.
#include <gtest/gtest.h>

#include <filesystem>

#include "hilorl/core/rng.hpp"
#include "hilorl/core/run_config.hpp"
#include "hilorl/core/trainer.hpp"
#include "hilorl/core/volley.hpp"

using namespace hilorl;
namespace fs = std::filesystem;

TEST(FetchPipeline, LearnsFarAboveARandomPlannerOverTheSameOptions) {
  Registry reg;
  reg.load_search_path();
  TrainOptions o;
  o.config = resolve_run_config("", R"({"env": {"id": "env.fetch_bullet", "config": {"task": "pick_place"}}})",
                                {"seed=0", "pretrain.steps=30000", "planner_training.epochs=60", "planner_training.episodes=16",
                                 "joint.epochs=5", "eval.episodes=100",
                                 // annealed within the small budget: the hard circuit matches the trained soft model
                                 "planner.config.temperature_decay=0.95"});
  o.out_dir = (fs::temp_directory_path() / ("hilorl-fetch-pipeline-" + std::to_string(::getpid()))).string();
  Trainer t(reg, o);
  const double trained = t.run().metrics.at("success").mean;
  // The same options under a uniform choice among the available ones, on the same episodes.
  Rng pick(11);
  VolleyHooks uniform;
  uniform.decide = [&](const double*, const uint32_t* available, uint32_t) {
    std::vector<uint32_t> can;
    for (uint32_t c = 0; c < t.hierarchy().option_count(); ++c)
      if (available[c]) can.push_back(c);
    return can[pick.next() % can.size()];
  };
  double random = 0;
  const auto eps = run_volley_episodes(t.hierarchy(), Rng::derive(o.config["seed"], 999), 100, VolleyMode::evaluate,
                                       VolleyParams::from(o.config), &uniform);
  const int sm = t.hierarchy().success_metric();
  for (const Episode& e : eps) random += e.metrics[sm] / eps.size();
  std::printf("trained %.3f, uniform planner %.3f\n", trained, random);
  EXPECT_GE(trained, 0.7);
  EXPECT_GE(trained, random + 0.5);
  fs::remove_all(o.out_dir);
}
