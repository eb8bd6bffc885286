// Model selection's rule, its checkpointed state and the arithmetic of restarts, without a run.
#include <gtest/gtest.h>

#include "hilorl/core/error.hpp"
#include "hilorl/core/evaluation.hpp"
#include "hilorl/core/selection.hpp"

using namespace hilorl;

namespace {

std::vector<uint8_t> state(uint8_t tag) { return {tag}; }

}  // namespace

TEST(Selection, KeepsTheSmallestShortfallThenTheHighestScoreThenTheLater) {
  Selection s;
  s.offer(5, 0.3, 1, [] { return state(1); });
  s.offer(9, 0.4, 2, [] { return state(2); });  // further outside the bounds
  s.offer(1, 0.0, 3, [] { return state(3); });  // within them
  s.offer(0.5, 0.0, 4, [] { return state(4); });
  s.offer(1, 0.0, 5, [] { return state(5); });  // equals epoch 3's: the later is kept
  s.offer(1, 0.0, 6, [] { return state(6); });
  const auto kept = s.end(7);
  ASSERT_TRUE(kept);
  EXPECT_EQ(kept->epoch, 6u);
  EXPECT_EQ(kept->state, state(6));
  EXPECT_FALSE(s.end(7)) << "end() leaves the selection empty";
}

TEST(Selection, SavesOnlyWhatItKeeps) {
  Selection s;
  int saves = 0;
  s.offer(2, 0, 1, [&] { return ++saves, state(1); });
  s.offer(1, 0, 2, [&] { return ++saves, state(2); });
  EXPECT_EQ(saves, 1);
}

TEST(Selection, TheLastCandidateIsNotReturned) {
  Selection s;
  s.set_start(state(9));
  s.offer(1, 0, 4, [] { return state(4); });
  EXPECT_FALSE(s.end(4)) << "the stage's state already is the kept one";
  EXPECT_TRUE(s.start().empty());
}

TEST(Selection, RoundTripsThroughACheckpointOfEachVersion) {
  Selection s;
  s.set_start(state(7));
  s.offer(2.5, 0.25, 3, [] { return state(3); });
  sdk::Writer w;
  s.write(w);
  Selection back;
  sdk::Reader r(w.bytes.data(), w.bytes.size(), "test");
  back.read(r, 4);
  r.expect_end();
  EXPECT_EQ(back.start(), state(7));
  const auto kept = back.end(9);
  ASSERT_TRUE(kept);
  EXPECT_EQ(kept->score, 2.5);
  EXPECT_EQ(kept->shortfall, 0.25);
  EXPECT_EQ(kept->epoch, 3u);
  EXPECT_EQ(kept->state, state(3));

  Selection v1;  // version 1 had none of it
  sdk::Reader none(w.bytes.data(), 0, "test");
  v1.read(none, 1);
  EXPECT_FALSE(v1.end(1));
}

TEST(Runs, NumbersTheUnitsOnAcrossRuns) {
  const Runs r{.length = 10, .count = 3};
  EXPECT_EQ(r.total(), 30u);
  EXPECT_EQ(r.run(0), 0u);
  EXPECT_EQ(r.run(10), 1u);
  EXPECT_EQ(r.within(23), 3u);
  EXPECT_EQ(r.end_of_run(0), 10u);
  EXPECT_EQ(r.end_of_run(19), 20u);
}

TEST(SelectParams, ScoresAndBoundsAValidation) {
  const auto section = nlohmann::json::parse(
      R"({"episodes": 5, "every": 2, "restarts": 1, "by": "success", "at_most": {"crashed": 0.1}, "at_least": {"return": 3}})");
  const SelectParams p = SelectParams::from(section, "joint.select", "env.test", {"crashed", "arrived"}, 1);
  EvalReport v;
  v.ret.mean = 2;
  v.metrics["crashed"].mean = 0.25;
  v.metrics["arrived"].mean = 0.75;
  EXPECT_EQ(p.score(v), 0.75) << "\"success\" names the environment's success metric";
  EXPECT_DOUBLE_EQ(p.shortfall(v), 0.15 + 1.0);
  EXPECT_TRUE(p.validates(2, 5));
  EXPECT_FALSE(p.validates(3, 5));
  EXPECT_TRUE(p.validates(5, 5)) << "and after a run's last epoch";
  EXPECT_THROW(SelectParams::from(section, "joint.select", "env.test", {"crashed"}, -1), Error);
}
