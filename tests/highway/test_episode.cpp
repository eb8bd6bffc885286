// Episodes: determinism, save / restore, the scripted drives (lane keeper, constant braking,
// overtaking), the skills' done tests, config validation and allocation-free steps.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "../common/alloc_counter.hpp"  // to check that a step allocates nothing after warm-up
#include "drivers.hpp"
#include "highway_sim.hpp"

using namespace highway;

namespace {

struct Outcome {
  bool crashed = false, success = false;
  uint32_t steps = 0;
  double speed = 0;
};

template <class Policy>
Outcome drive(Sim& sim, uint64_t seed, Policy&& policy) {
  sim.reset(seed);
  double o[kObsDim], act[2], m[kMetricCount];
  sim.observe(o);
  Outcome out;
  for (uint32_t t = 0; t < sim.config().max_episode_steps(); ++t) {
    policy(o, act);
    const StepOut s = sim.step(act[0], act[1]);
    sim.observe(o);
    ++out.steps;
    if (s.terminated) break;
  }
  sim.metrics(m);
  out.crashed = m[0] > 0.5;
  out.speed = m[1];
  out.success = m[5] > 0.5;
  return out;
}

}  // namespace

TEST(Episode, SameSeedSameTrajectoryOtherSeedDiffers) {
  Config c;
  Sim a(c), b(c);
  auto roll = [](Sim& s, uint64_t seed) {
    s.reset(seed);
    Rng rng(99);
    std::vector<double> trace;
    double o[kObsDim];
    for (uint32_t t = 0; t < 60; ++t) {
      const StepOut r = s.step(rng.uniform(-1, 1), rng.uniform(-0.1, 0.1));
      s.observe(o);
      trace.insert(trace.end(), o, o + kObsDim);
      trace.push_back(r.reward);
      if (r.terminated) break;
    }
    return trace;
  };
  const auto t1 = roll(a, 42), t2 = roll(b, 42), t3 = roll(a, 43);
  EXPECT_EQ(t1, t2);
  EXPECT_NE(t1, t3);
  EXPECT_EQ(roll(a, 42), t1);  // a reused instance too
}

TEST(Episode, SaveRestoreContinuesExactly) {
  Config c;
  Sim sim(c);
  sim.reset(7);
  Rng rng(1);
  double o[kObsDim], m1[kMetricCount], m2[kMetricCount];
  for (int t = 0; t < 30; ++t) sim.step(drivers::idm_action((sim.observe(o), o), 30), rng.uniform(-0.02, 0.02));
  const std::vector<uint8_t> blob = sim.save();
  Rng actions(5);
  std::vector<std::pair<double, double>> acts;
  for (int t = 0; t < 40; ++t) acts.emplace_back(actions.uniform(-1, 1), actions.uniform(-0.05, 0.05));
  auto continue_from = [&](Sim& s) {
    std::vector<double> trace;
    for (const auto& [a0, a1] : acts) {
      const StepOut r = s.step(a0, a1);
      s.observe(o);
      trace.insert(trace.end(), o, o + kObsDim);
      trace.push_back(r.reward);
    }
    return trace;
  };
  const auto original = continue_from(sim);
  sim.metrics(m1);
  Sim fresh(c);
  fresh.reset(12345);  // something else entirely, then overwritten
  fresh.restore(blob.data(), blob.size());
  EXPECT_EQ(fresh.save(), blob);  // byte-identical re-save
  const auto replay = continue_from(fresh);
  fresh.metrics(m2);
  EXPECT_EQ(original, replay);
  for (uint32_t i = 0; i < kMetricCount; ++i) EXPECT_EQ(m1[i], m2[i]) << metric_name(i);
  EXPECT_EQ(sim.save(), fresh.save());
}

TEST(Episode, BadStateBlobsAreRejected) {
  Config c;
  Sim sim(c);
  sim.reset(3);
  std::vector<uint8_t> blob = sim.save();
  const std::vector<uint8_t> before = sim.save();
  EXPECT_THROW(sim.restore(blob.data(), blob.size() - 1), std::runtime_error);
  EXPECT_THROW(sim.restore(blob.data(), 3), std::runtime_error);
  EXPECT_THROW(sim.restore(nullptr, 0), std::runtime_error);
  std::vector<uint8_t> bad = blob;
  bad[0] ^= 0xff;
  EXPECT_THROW(sim.restore(bad.data(), bad.size()), std::runtime_error);
  Rng rng(2);
  std::vector<uint8_t> noise(blob.size());
  for (auto& b : noise) b = static_cast<uint8_t>(rng.next());
  EXPECT_THROW(sim.restore(noise.data(), noise.size()), std::runtime_error);
  Config other = c;
  other.lanes_count = 3;
  Sim sim3(other);
  EXPECT_THROW(sim3.restore(blob.data(), blob.size()), std::runtime_error);  // foreign config
  EXPECT_EQ(sim.save(), before);  // failed restores leave the state alone
}

TEST(Episode, ScriptedLaneKeeperSurvivesDefaultHighway) {
  Config c;
  Sim sim(c);
  int survived = 0;
  double speed = 0;
  const int n = 100;
  for (int s = 0; s < n; ++s) {
    const Outcome o = drive(sim, 1000 + s, [&](const double* ob, double* a) { drivers::lane_keeper(ob, 4, a); });
    survived += !o.crashed;
    speed += o.speed;
    if (!o.crashed) {
      EXPECT_TRUE(o.success);
      EXPECT_EQ(o.steps, 100u);
    }
  }
  EXPECT_GE(survived, 95) << "of " << n;
  EXPECT_GT(speed / n, 18.0);
}

TEST(Episode, DefaultIsAMeaningfulDrive) {
  // Holding 25 m/s straight (zero action) for 100 steps must crash often: the traffic matters.
  Config c;
  Sim sim(c);
  int crashed = 0;
  for (int s = 0; s < 60; ++s) crashed += drive(sim, 500 + s, [](const double*, double* a) { a[0] = a[1] = 0; }).crashed;
  EXPECT_GE(crashed, 15) << "of 60";
}

TEST(Episode, ConstantBrakingCrawls) {
  Config c;
  Sim sim(c);
  for (int s = 0; s < 10; ++s) {
    const Outcome o = drive(sim, 77 + s, [](const double*, double* a) { a[0] = -1, a[1] = 0; });
    EXPECT_FALSE(o.crashed);
    EXPECT_EQ(o.steps, 100u);
    EXPECT_LT(o.speed, 5.0);  // the paper's flat SAC / PPO crawl at 10-12 m/s
    EXPECT_TRUE(o.success);
  }
}

TEST(Episode, LeavingTheRoadEndsTheEpisode) {
  Config c;
  Sim sim(c);
  const Outcome o = drive(sim, 3, [](const double*, double* a) { a[0] = 0, a[1] = 0.5; });
  EXPECT_TRUE(o.crashed);
  EXPECT_LT(o.steps, 20u);
  c.offroad_terminal = false;
  Sim free_sim(c);
  free_sim.reset(3);
  StepOut last;
  for (int t = 0; t < 10; ++t) last = free_sim.step(0, t < 2 ? 0.5 : 0);
  EXPECT_FALSE(free_sim.ego_on_road());
  EXPECT_EQ(last.reward, 0.0);  // no reward off the road
}

TEST(Episode, RewardIsHighwayEnvsOnForwardSpeed) {
  Config c;
  c.vehicles_count = 0;
  c.initial_lane_id = 3;
  Sim sim(c);
  sim.reset(1);
  StepOut r = sim.step(0, 0);  // 25 m/s straight in the rightmost lane
  const double raw = 0.1 * 1.0 + 0.4 * 0.5;
  EXPECT_NEAR(r.reward, (raw + 1) / 1.5, 1e-9);
  // Turned sideways the raw speed stays, the forward speed (and the reward) drops.
  sim.vehicles()[0].heading = 1.2;
  sim.refresh();
  r = sim.step(0, 0);
  EXPECT_LT(r.reward, (0.1 + 1) / 1.5 + 1e-9);
}

TEST(Overtake, ScriptedOvertakeSucceeds) {
  Config c;
  c.scenario = Scenario::Overtake;
  c.vehicles_count = 1;
  Sim sim(c);
  int successes = 0;
  for (int s = 0; s < 10; ++s) {
    sim.reset(s);
    const int32_t home = static_cast<int32_t>(sim.start_lane());
    double o[kObsDim];
    sim.observe(o);
    // Merge left when the slow car is within 30 m, accelerate past it, come back 10 m ahead.
    int phase = 0;
    bool terminated = false;
    for (uint32_t t = 0; t < c.max_episode_steps() && !terminated; ++t) {
      const Vehicle& car = sim.vehicles()[sim.overtake_car()];
      const double dx = car.x - sim.ego().x;
      if (phase == 0 && dx < 30) phase = 1;
      if (phase == 1 && dx < -12) phase = 2;
      const int lane = phase == 1 ? home - 1 : home;
      const double a = phase == 1 ? drivers::clamp1((30 - o[3]) / 5) : drivers::clamp1((27 - o[3]) / 5);
      const StepOut r = sim.step(a, drivers::steer_to(o, lane * c.lane_width));
      sim.observe(o);
      terminated = r.terminated;
    }
    double m[kMetricCount];
    sim.metrics(m);
    EXPECT_EQ(m[0], 0.0) << "seed " << s;
    successes += m[5] > 0.5;
    EXPECT_TRUE(terminated) << "success ends the episode";
  }
  EXPECT_EQ(successes, 10);
  // Staying behind the slow car never succeeds.
  const Outcome o = drive(sim, 3, [&](const double* ob, double* a) { drivers::lane_keeper(ob, 4, a); });
  EXPECT_FALSE(o.success);
  EXPECT_FALSE(o.crashed);
}

TEST(Skills, ScriptedControllersReachEachDoneTest) {
  Config c;
  Sim sim(c);
  for (uint32_t skill = 0; skill < kSkillCount; ++skill) {
    int reached = 0;
    for (uint64_t seed = 0; seed < 10; ++seed) {
      sim.skill_reset(skill, seed);
      double o[kObsDim];
      sim.observe(o);
      const double start_lane = std::round(o[obs::kL0]);
      double target_y = start_lane * c.lane_width;
      if (skill == kMergeLeft) target_y -= c.lane_width;
      if (skill == kMergeRight) target_y += c.lane_width;
      const double v_start = o[3];
      bool done = false;
      double reward_sum = 0;
      for (int t = 0; t < 60 && !done; ++t) {
        double goal = v_start;
        if (skill == kAccelerate) {
          goal = 30;
          if (o[obs::kAhead] > 0.5) {
            const double vf = o[obs::kAhead + 3], gap = o[obs::kAhead + 1] * kXUnit - 5;
            goal = std::max(0.0, std::min(goal, vf + (gap - 10 - 1.5 * vf) / 2));
          }
        }
        if (skill == kDecelerate) {
          goal = 20;
          if (o[obs::kAhead] > 0.5 && o[obs::kAhead + 1] * kXUnit <= 60) goal = std::min(goal, o[obs::kAhead + 3] - 2);
        }
        if (skill == kAccelerate || skill == kDecelerate) {
          EXPECT_NEAR(goal, sim.skill_goal_speed(skill), 1e-9) << skill_name(skill);
        }
        const StepOut r = sim.step(drivers::clamp1((goal - o[3]) / 5), drivers::steer_to(o, target_y));
        sim.observe(o);
        double rew;
        sim.skill_status(skill, &rew, &done);
        EXPECT_TRUE(std::isfinite(rew));
        reward_sum += rew;
        if (r.terminated) break;
      }
      reached += done;
    }
    EXPECT_GE(reached, 9) << skill_name(skill);
  }
}

TEST(Skills, StartStatesAndRewardShape) {
  Config c;
  Sim sim(c);
  for (uint64_t seed = 0; seed < 20; ++seed) {
    sim.skill_reset(kMergeLeft, seed);
    EXPECT_GE(sim.ego().lane, 1);
    sim.skill_reset(kMergeRight, seed);
    EXPECT_LE(sim.ego().lane, c.lanes_count - 2);
  }
  // Merge reward grows as the ego gets closer to the target lane.
  sim.skill_reset(kMergeRight, 4);
  double r0, r1;
  bool d;
  sim.skill_status(kMergeRight, &r0, &d);
  EXPECT_FALSE(d);
  sim.vehicles()[0].y += 2.0;
  sim.refresh();
  sim.skill_status(kMergeRight, &r1, &d);
  EXPECT_GT(r1, r0);
  // Accelerate aims at 30 m/s on a free road and is capped behind a slower car: a car 50 m
  // ahead (centre to centre) at 22 m/s gives 22 + (45 - 10 - 1.5 x 22) / 2 = 23 m/s.
  sim.skill_reset(kAccelerate, 9);
  {
    auto& v = sim.vehicles();
    v.resize(1);
    Vehicle f = v[0];
    f.is_ego = 0;
    f.x += 50, f.speed = 22, f.heading = 0;
    v.push_back(f);
    sim.refresh();
    EXPECT_NEAR(sim.skill_goal_speed(kAccelerate), 23, 1e-9);
    v[1].x = v[0].x + 20;  // too close: the goal drops below the car's speed
    sim.refresh();
    EXPECT_NEAR(sim.skill_goal_speed(kAccelerate), 22 + (15 - 10 - 1.5 * 22) / 2.0, 1e-9);
    v.resize(1);
    sim.refresh();
    EXPECT_NEAR(sim.skill_goal_speed(kAccelerate), 30, 1e-9);
  }
  // Half of the accelerate starts put a slower car (lane changes off) 20-60 m ahead in the ego's
  // lane; the rest start on a clear 40 m or in the traffic as it is, with 15 m clear ahead.
  int placed = 0, fast = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    sim.skill_reset(kAccelerate, seed);
    const auto& v = sim.vehicles();
    double nearest = 1e9, vf = 0;
    bool fixed = false;
    for (size_t i = 1; i < v.size(); ++i)
      if (v[i].lane == v[0].lane && v[i].x > v[0].x && v[i].x - v[0].x < nearest)
        nearest = v[i].x - v[0].x, vf = v[i].speed, fixed = !v[i].enable_lane_change;
    EXPECT_GE(nearest - 5, 15 - 1e-9) << "seed " << seed;
    if (fixed) {
      ++placed;
      EXPECT_GE(nearest - 5, 20 - 1e-9) << "seed " << seed;
      EXPECT_LE(nearest - 5, 60 + 1e-9) << "seed " << seed;
      EXPECT_LT(vf, v[0].speed) << "seed " << seed;
    }
    EXPECT_GE(v[0].speed, 15 - 1e-9);
    EXPECT_LE(v[0].speed, 35 + 1e-9);
    if (v[0].speed > 30) ++fast;  // above the goal: holding 30 m/s is learned from both sides
  }
  EXPECT_GE(placed, 12);
  EXPECT_LE(placed, 28);
  EXPECT_GE(fast, 4);
  {
    sim.skill_reset(kAccelerate, 9);
    auto& v = sim.vehicles();
    v.resize(1);
    v[0].y = 4 * v[0].lane, v[0].heading = 0, v[0].speed = 20;
    Vehicle f = v[0];
    f.is_ego = 0, f.speed = 20;
    f.x = v[0].x + 5 + 40;  // 2 s gap: no time-gap penalty
    v.push_back(f);
    sim.refresh();
    double far_r, near_r;
    bool dn;
    EXPECT_NEAR(sim.skill_goal_speed(kAccelerate), 20, 1e-9);  // 20 + (40 - 10 - 1.5 x 20) / 2: follow
    sim.skill_status(kAccelerate, &far_r, &dn);
    v[1].x = v[0].x + 5 + 15;  // 0.75 s gap: half of 1.5 s, penalty 2 x 0.5
    sim.refresh();
    EXPECT_NEAR(sim.skill_goal_speed(kAccelerate), 7.5, 1e-9);  // 20 + (15 - 10 - 1.5 x 20) / 2
    sim.skill_status(kAccelerate, &near_r, &dn);
    // Far, the car followed at the goal holds the done test (+1); near, the speed error 12.5
    // (-1.25) and the time-gap penalty (-1).
    EXPECT_NEAR(near_r - far_r, -1 - 1.25 - 1, 1e-9);
    // Far above the capped goal, braking still pays: 27.5 m/s off costs 2.75 (not the 1 of a
    // term saturating at 10 m/s) against 1.75 at 25 m/s; time gaps 0.43 / 0.6 s of 1.5 s.
    double at25, at35;
    v[0].speed = 25;
    sim.refresh();
    sim.skill_status(kAccelerate, &at25, &dn);
    v[0].speed = 35;
    sim.refresh();
    sim.skill_status(kAccelerate, &at35, &dn);
    EXPECT_NEAR(at35 - at25, -1.0 - 2 * (15.0 / 37.5 - 15.0 / 52.5), 1e-9);
  }
  {
    // A car straddling a lane line has the cars of both lanes ahead of it: the goal, the
    // reward and the `ahead` row all see the slow car in the lane it half occupies.
    sim.skill_reset(kAccelerate, 9);
    auto& v = sim.vehicles();
    v.resize(1);
    v[0].y = 10.1, v[0].heading = 0, v[0].speed = 25;  // between lanes 2 (y = 8) and 3 (y = 12)
    Vehicle f = v[0];
    f.is_ego = 0, f.speed = 20, f.y = 12;
    f.x = v[0].x + 5 + 15;
    v.push_back(f);
    sim.refresh();
    EXPECT_EQ(sim.ego().lane, 3);
    EXPECT_NEAR(sim.skill_goal_speed(kAccelerate), 7.5, 1e-9);  // 20 + (15 - 10 - 1.5 x 20) / 2
    v[0].y = 9.9;  // closest lane 2: the car is still the one ahead
    sim.refresh();
    EXPECT_EQ(sim.ego().lane, 2);
    EXPECT_NEAR(sim.skill_goal_speed(kAccelerate), 7.5, 1e-9);
    double o[kObsDim];
    sim.observe(o);
    EXPECT_EQ(o[obs::kAhead], 1);
    EXPECT_NEAR(o[obs::kAhead + 1], 20.0 / 5, 1e-9);  // 20 m = 4 vehicle lengths
  }
  {
    // accelerate is done at a settled goal only after 5 s of driving.
    sim.skill_reset(kAccelerate, 9);
    auto& v = sim.vehicles();
    v.resize(1);
    v[0].y = 4 * v[0].lane, v[0].heading = 0, v[0].speed = 30;
    sim.refresh();
    double r;
    bool dn = true;
    sim.skill_status(kAccelerate, &r, &dn);
    EXPECT_FALSE(dn);
    int t = 0;
    for (; t < 100 && !dn; ++t) {
      sim.step(0.0, 0.0);  // acceleration 0: hold 30 m/s on the free road
      sim.skill_status(kAccelerate, &r, &dn);
    }
    EXPECT_TRUE(dn);
    EXPECT_EQ(t, 25);  // 5 s at 5 Hz
  }
  // Same seed, same start.
  sim.skill_reset(kAccelerate, 9);
  const auto a = sim.save();
  sim.skill_reset(kAccelerate, 9);
  EXPECT_EQ(sim.save(), a);
  EXPECT_THROW(sim.skill_reset(4, 0), std::out_of_range);
  Config one = c;
  one.lanes_count = 1;
  Sim single(one);
  EXPECT_THROW(single.skill_reset(kMergeLeft, 0), std::invalid_argument);
}

TEST(Skills, AccelerateHeadwayAndLaneHold) {
  // accelerate_headway is the time gap of accelerate's goal and of its time-gap penalty;
  // accelerate_holds_lane measures its lane error to the lane it started in, so that drifting
  // into the next lane (a lane change nobody checked) costs instead of resetting the error.
  Config c;
  c.steering_mode = SteeringMode::LateralSpeed;
  c.accelerate_headway = 1.0;
  c.accelerate_holds_lane = true;
  Sim hold(c);
  c.accelerate_holds_lane = false;
  Sim nearest(c);
  for (Sim* sim : {&hold, &nearest}) {
    sim->skill_reset(kAccelerate, 9);
    auto& v = sim->vehicles();
    v.resize(1);
    v[0].y = 4 * v[0].lane, v[0].heading = 0, v[0].speed = 20;
    Vehicle f = v[0];
    f.is_ego = 0, f.speed = 20;
    f.x = v[0].x + 5 + 40;
    v.push_back(f);
    sim->refresh();
    EXPECT_NEAR(sim->skill_goal_speed(kAccelerate), 20 + (40 - 10 - 1.0 * 20) / 2.0, 1e-9);  // 25
    double far_r, near_r;
    bool dn;
    sim->skill_status(kAccelerate, &far_r, &dn);
    v[1].x = v[0].x + 5 + 15;  // 0.75 s: a quarter below 1 s, penalty 2 x 0.25 (at 1.5 s it is 2 x 0.5)
    sim->refresh();
    EXPECT_NEAR(sim->skill_goal_speed(kAccelerate), 20 + (15 - 10 - 20) / 2.0, 1e-9);  // 12.5
    sim->skill_status(kAccelerate, &near_r, &dn);
    // Speed error 5 -> 7.5 (-0.5 -> -0.75), penalty 0 -> 0.5.
    EXPECT_NEAR(near_r - far_r, -0.25 - 0.5, 1e-9);
  }
  // On the free road at 30 m/s, centred on the neighbour lane: the nearest-lane keeper is at its
  // goal (+1), the lane holder one lane width off (-1) and not done.
  double r_hold, r_nearest;
  bool d_hold, d_nearest;
  for (Sim* sim : {&hold, &nearest}) {
    auto& v = sim->vehicles();
    v.resize(1);
    const int32_t start = v[0].lane, other = start == 0 ? 1 : start - 1;
    v[0].y = 4 * other, v[0].speed = 30;
    sim->refresh();
    EXPECT_EQ(sim->ego().lane, other);
  }
  hold.skill_status(kAccelerate, &r_hold, &d_hold);
  nearest.skill_status(kAccelerate, &r_nearest, &d_nearest);
  EXPECT_NEAR(r_nearest, 1, 1e-9);
  EXPECT_NEAR(r_hold, -1, 1e-9);
  EXPECT_FALSE(d_hold);
}

TEST(Skills, CrashRewards) {
  // A crash pays accelerate_crash_reward to accelerate (default -10) and -3 to the other skills.
  for (double crash : {-10.0, -100.0}) {
    Config c;
    c.accelerate_crash_reward = crash;
    Sim sim(c);
    sim.skill_reset(kAccelerate, 9);
    auto& v = sim.vehicles();
    v.resize(1);
    Vehicle f = v[0];
    f.is_ego = 0, f.speed = 0, f.x = v[0].x + 3;  // overlapping the ego
    v.push_back(f);
    sim.refresh();
    EXPECT_TRUE(sim.step(0, 0).terminated);
    ASSERT_TRUE(sim.episode_crashed());
    double r;
    bool done = true;
    sim.skill_status(kAccelerate, &r, &done);
    EXPECT_EQ(r, crash);
    EXPECT_FALSE(done);
    for (uint32_t k : {kDecelerate, kMergeLeft, kMergeRight}) {
      sim.skill_status(k, &r, &done);
      EXPECT_EQ(r, -3) << skill_name(k);
    }
  }
}

TEST(Skills, TheOptionsCeilingInTraffic) {
  // What the four skills allow in the hilorl preset's traffic when done perfectly (GoalDriver):
  // nearly no crashes, and the closer headway is worth most of a m/s of mean speed. The learned
  // options and planners are measured against these numbers (docs/results.md).
  Config c;
  c.steering_mode = SteeringMode::LateralSpeed;
  c.merge_safe_braking = 4;
  auto drive = [&](double headway, bool merges) {
    c.accelerate_headway = headway;
    Sim sim(c);
    double crashed = 0, speed = 0, m[kMetricCount];
    const int episodes = 200;
    for (int ep = 0; ep < episodes; ++ep) {
      sim.reset(1000 + ep);
      drivers::GoalDriver d;
      if (!merges) d.gain = 1e9;
      for (uint32_t t = 0; t < c.max_episode_steps(); ++t)
        if (d.step(sim, t).terminated) break;
      sim.metrics(m);
      crashed += m[0], speed += m[1];
    }
    return std::pair{crashed / episodes, speed / episodes};
  };
  const auto [keep15_crashed, keep15_speed] = drive(1.5, false);
  const auto [keep10_crashed, keep10_speed] = drive(1.0, false);
  const auto [merge15_crashed, merge15_speed] = drive(1.5, true);
  const auto [merge10_crashed, merge10_speed] = drive(1.0, true);
  for (double x : {keep15_crashed, keep10_crashed, merge15_crashed, merge10_crashed}) EXPECT_LE(x, 0.02);
  EXPECT_GT(keep10_speed, keep15_speed + 0.4);
  EXPECT_GT(merge15_speed, keep15_speed + 0.8);  // the merges are worth about a m/s
  EXPECT_GT(merge10_speed, merge15_speed + 0.5);
  EXPECT_GE(merge10_speed, 24.3);
  std::printf("ceiling (200 episodes): lane keeping 1.5 s %.1f %% at %.2f m/s, 1.0 s %.1f %% at %.2f; with merges 1.5 s "
              "%.1f %% at %.2f, 1.0 s %.1f %% at %.2f\n",
              100 * keep15_crashed, keep15_speed, 100 * keep10_crashed, keep10_speed, 100 * merge15_crashed, merge15_speed,
              100 * merge10_crashed, merge10_speed);
}

TEST(Config, InvalidValuesNameTheKey) {
  auto key_of = [](auto mutate) {
    Config c;
    mutate(c);
    try {
      c.validate();
    } catch (const ConfigError& e) {
      return e.key;
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(key_of([](Config& c) { c.lanes_count = -2; }), "lanes_count");
  EXPECT_EQ(key_of([](Config& c) { c.simulation_frequency = 0; }), "simulation_frequency");
  EXPECT_EQ(key_of([](Config& c) { c.policy_frequency = 30; }), "policy_frequency");
  EXPECT_EQ(key_of([](Config& c) { c.vehicles_density = -1; }), "vehicles_density");
  EXPECT_EQ(key_of([](Config& c) { c.duration = std::nan(""); }), "duration");
  EXPECT_EQ(key_of([](Config& c) { c.initial_lane_id = 4; }), "initial_lane_id");
  EXPECT_EQ(key_of([](Config& c) { c.reward_speed_range[0] = 40; }), "reward_speed_range");
  EXPECT_EQ(key_of([](Config& c) { c.steering_range[1] = 2; }), "steering_range");
  EXPECT_EQ(key_of([](Config&) {}), "(accepted)");
}

TEST(Performance, StepsDoNotAllocateAfterWarmUp) {
  Config c;
  Sim sim(c);
  sim.reset(21);
  double o[kObsDim];
  for (int t = 0; t < 5; ++t) sim.step(0, 0);  // warm-up
  g_mallocs = 0;
  g_counting = true;
  uint32_t merges_available = 0;
  for (int t = 0; t < 50; ++t) {
    sim.observe(o);
    for (uint32_t k = 0; k < kSkillCount; ++k) merges_available += k >= kMergeLeft && sim.skill_available(k);
    sim.step(drivers::idm_action(o, 25), 0);
  }
  g_counting = false;
  EXPECT_EQ(g_mallocs.load(), 0);  // the initiation sets too: they are asked every decision
  EXPECT_GT(merges_available, 0u);
  // The counter works: a copy of the traffic allocates.
  g_counting = true;
  const auto copy = sim.vehicles();
  g_counting = false;
  EXPECT_GT(g_mallocs.load(), 0);
  EXPECT_EQ(copy.size(), sim.vehicles().size());
}

TEST(Steering, LateralSpeedModeTracksTheCommand) {
  Config c;
  c.steering_mode = SteeringMode::LateralSpeed;
  Sim sim(c);
  sim.reset(5);
  auto& v = sim.vehicles();
  v.resize(1);  // a free road
  v[0].y = 4.0, v[0].heading = 0, v[0].speed = 25;
  sim.refresh();
  for (int t = 0; t < 5; ++t) sim.step(0, 0);  // zero command: straight on
  EXPECT_NEAR(sim.ego().y, 4.0, 1e-12);
  EXPECT_NEAR(sim.ego().heading, 0.0, 1e-12);
  const double y0 = sim.ego().y;
  for (int t = 0; t < 5; ++t) sim.step(0, 1);  // +4 m/s to the right for 1 s, minus the heading lag
  const double moved = sim.ego().y - y0;
  EXPECT_GT(moved, 2.5);
  EXPECT_LT(moved, 4.0);
  EXPECT_NEAR(sim.ego().heading, std::asin(4.0 / 25), 0.03);
  // Save mid-manoeuvre: the held command is part of the state.
  const auto blob = sim.save();
  auto run = [&](Sim& s) {
    for (int t = 0; t < 15; ++t) {
      double o[kObsDim];
      s.observe(o);
      const double ey = o[obs::kEgo + 2] - 8.0;  // lane 2's centre
      s.step(0, drivers::clamp1(-ey / 2));
    }
    return s.ego();
  };
  Sim other(c);
  other.restore(blob.data(), blob.size());
  const Vehicle a = run(sim), b = run(other);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.heading, b.heading);
  EXPECT_NEAR(a.y, 8.0, 0.1);  // a proportional command settles on the lane centre
  EXPECT_NEAR(a.heading, 0.0, 0.01);
  EXPECT_FALSE(sim.episode_crashed());

  // Road-edge assist: a full command towards a missing lane keeps the car on the road.
  Sim edge(c);
  edge.reset(5);
  edge.vehicles().resize(1);
  edge.vehicles()[0].y = 0.0, edge.vehicles()[0].heading = 0;
  edge.refresh();
  for (int t = 0; t < 25; ++t) EXPECT_FALSE(edge.step(0, -1).terminated) << t;
  EXPECT_TRUE(edge.ego_on_road());
  EXPECT_GT(edge.ego().y, -0.5);
}
