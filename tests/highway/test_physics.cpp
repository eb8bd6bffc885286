// IDM, MOBIL, the steering controller, the bicycle model, lanes and spawning against values
// computed by hand from highway-env's equations.
#include <gtest/gtest.h>

#include <cmath>

#include "highway_sim.hpp"

using namespace highway;

namespace {

Config empty_road(int lanes = 3) {
  Config c;
  c.lanes_count = lanes;
  c.vehicles_count = 6;  // capacity for hand-placed cars
  return c;
}

// A sim whose vehicles are replaced by hand-placed ones (the ego first).
struct Road {
  Sim sim;
  explicit Road(const Config& c) : sim(c) { sim.vehicles().resize(1); }
  int add(int lane, double x, double speed, double target_speed, double lateral = 0) {
    Vehicle c;
    c.x = x;
    c.y = lane * sim.config().lane_width + lateral;
    c.speed = speed;
    c.target_speed = target_speed;
    c.lane = c.target_lane = lane;
    c.delta = 4.0;
    sim.vehicles().push_back(c);
    return static_cast<int>(sim.vehicles().size()) - 1;
  }
  void park_ego(double x, int lane = 0) {
    Vehicle& e = sim.vehicles()[0];
    e.x = x, e.y = lane * sim.config().lane_width, e.speed = 0, e.heading = 0;
  }
};

}  // namespace

TEST(Idm, FreeRoadAcceleration) {
  Road r(empty_road());
  r.park_ego(-1000, 2);
  const int c = r.add(0, 0, 20, 25);
  r.sim.refresh();
  // a = 3 (1 - (20 / 25)^4) = 3 * 0.5904
  EXPECT_NEAR(r.sim.idm_acceleration(c, c, -1), 1.7712, 1e-12);
  // At the desired speed IDM holds; above it, it brakes.
  r.sim.vehicles()[c].speed = 25;
  EXPECT_NEAR(r.sim.idm_acceleration(c, c, -1), 0.0, 1e-12);
}

TEST(Idm, CarFollowingAcceleration) {
  Road r(empty_road());
  r.park_ego(-1000, 2);
  const int f = r.add(0, 0, 20, 25);
  const int l = r.add(0, 30, 15, 15);
  r.sim.refresh();
  // d* = 10 + 1.5 * 20 + 20 * 5 / (2 sqrt(15)); a = 1.7712 - 3 (d* / 30)^2
  const double ds = 10 + 30 + 100 / (2 * std::sqrt(15.0));
  EXPECT_NEAR(r.sim.desired_gap(f, l), ds, 1e-12);
  EXPECT_NEAR(r.sim.idm_acceleration(f, f, l), 1.7712 - 3 * (ds / 30) * (ds / 30), 1e-12);
  EXPECT_EQ(r.sim.neighbours(f, 0).first, l);
  // The frame clips the IDM command to -6 m/s^2: the follower slows by 6 / 15 in one frame.
  r.sim.vehicles()[f].timer = 0;
  r.sim.vehicles()[l].timer = 0;
  r.sim.frame();
  EXPECT_NEAR(r.sim.vehicles()[f].speed, 20 - 6.0 / 15, 1e-12);
}

TEST(Idm, NeighboursUseTheLaneMargin) {
  Road r(empty_road());
  r.park_ego(-1000, 2);
  const int me = r.add(1, 0, 20, 20);
  const int in = r.add(0, 20, 20, 20, 1.0);   // 3 m from lane 1's centre: counts (<= w/2 + 1)
  const int out = r.add(0, 10, 20, 20, 0.9);  // 3.1 m away: does not
  const int behind = r.add(1, -15, 20, 20);
  r.sim.refresh();
  const auto [front, rear] = r.sim.neighbours(me, 1);
  EXPECT_EQ(front, in);
  EXPECT_EQ(rear, behind);
  (void)out;
}

TEST(Steering, ControllerMatchesHighwayEnv) {
  Road r(empty_road());
  r.park_ego(-1000, 2);
  const int c = r.add(1, 0, 20, 20, 1.0);  // 1 m right of lane 1's centre, heading 0
  r.sim.refresh();
  const double lat_cmd = -(5.0 / 3.0) * 1.0;
  const double heading_ref = std::asin(lat_cmd / 20);
  const double rate = 5.0 * heading_ref;
  const double steering = std::atan(2 * std::tan(std::asin(2.5 / 20 * rate)));
  EXPECT_NEAR(r.sim.idm_steering_tan(c, 1), std::tan(steering), 1e-12);
  // Saturation: far off the lane at low speed the steering is clipped to pi/3.
  r.sim.vehicles()[c].y = 40;
  r.sim.vehicles()[c].speed = 1;
  EXPECT_NEAR(r.sim.idm_steering_tan(c, 1), -std::tan(3.14159265358979323846 / 3), 1e-12);
}

TEST(Bicycle, OneFrameOfTheEgo) {
  Config cfg = empty_road();
  cfg.vehicles_count = 0;
  Sim sim(cfg);
  Vehicle& e = sim.vehicles()[0];
  e.x = 100, e.y = 4, e.heading = 0.1, e.speed = 20;
  sim.refresh();
  sim.set_ego_action(2.0, 0.2);
  sim.frame();
  const double dt = 1.0 / 15, beta = std::atan(0.5 * std::tan(0.2));
  EXPECT_NEAR(sim.vehicles()[0].x, 100 + 20 * std::cos(0.1 + beta) * dt, 1e-12);
  EXPECT_NEAR(sim.vehicles()[0].y, 4 + 20 * std::sin(0.1 + beta) * dt, 1e-12);
  EXPECT_NEAR(sim.vehicles()[0].heading, 0.1 + 20 * std::sin(beta) / 2.5 * dt, 1e-12);
  EXPECT_NEAR(sim.vehicles()[0].speed, 20 + 2 * dt, 1e-12);
}

TEST(Bicycle, EgoSpeedIsClippedToItsRange) {
  Config cfg = empty_road();
  cfg.vehicles_count = 0;
  Sim sim(cfg);
  sim.vehicles()[0].speed = 0.1;
  sim.set_ego_action(-5, 0);
  sim.frame();
  EXPECT_EQ(sim.vehicles()[0].speed, 0.0);  // no reversing on the highway
}

TEST(Mobil, AcceptsAFreeLaneWhenStuckBehindASlowCar) {
  Road r(empty_road(2));
  r.park_ego(-1000, 1);
  const int me = r.add(1, 0, 25, 30);
  r.add(1, 25, 15, 15);  // slow leader
  r.sim.refresh();
  EXPECT_TRUE(r.sim.mobil(me, 0));
}

TEST(Mobil, RejectsWhenTheNewFollowerWouldBrakeHard) {
  Road r(empty_road(2));
  r.park_ego(-1000, 1);
  const int me = r.add(1, 0, 25, 30);
  r.add(1, 25, 15, 15);
  const int fast = r.add(0, -8, 30, 30);  // right behind in the target lane
  r.sim.refresh();
  // Its predicted acceleration behind us: 3 (1 - 1) - 3 (d* / 8)^2, far below -2.
  EXPECT_LT(r.sim.idm_acceleration(me, fast, me), -2.0);
  EXPECT_FALSE(r.sim.mobil(me, 0));
}

TEST(Mobil, RejectsWithoutAnAccelerationGain) {
  Road r(empty_road(2));
  r.park_ego(-1000, 1);
  const int me = r.add(1, 0, 25, 30);  // free road in both lanes: no gain
  r.sim.refresh();
  EXPECT_FALSE(r.sim.mobil(me, 0));
}

TEST(Initiation, MergesNeedTheirLaneAndASafeGap) {
  auto place_ego = [](Road& r, int lane) {
    Vehicle& e = r.sim.vehicles()[0];
    e.x = 0, e.y = lane * r.sim.config().lane_width, e.speed = 25, e.heading = 0;
  };
  {
    Road r(empty_road(3));
    place_ego(r, 1);
    r.sim.refresh();
    for (uint32_t k = 0; k < kSkillCount; ++k) EXPECT_TRUE(r.sim.skill_available(k)) << skill_name(k);
  }
  {
    Road r(empty_road(3));
    place_ego(r, 0);  // leftmost lane: nowhere to merge left
    r.sim.refresh();
    EXPECT_FALSE(r.sim.skill_available(kMergeLeft));
    EXPECT_TRUE(r.sim.skill_available(kMergeRight));
  }
  {
    Road r(empty_road(3));
    place_ego(r, 1);
    r.add(0, -8, 30, 30);  // faster car close behind on the left: it would brake 3 (d* / 8)^2 >> 2
    r.add(2, 6, 25, 25);   // a car beside us on the right: we would brake hard behind it
    r.sim.refresh();
    EXPECT_TRUE(r.sim.skill_available(kAccelerate));
    EXPECT_TRUE(r.sim.skill_available(kDecelerate));
    EXPECT_FALSE(r.sim.skill_available(kMergeLeft));
    EXPECT_FALSE(r.sim.skill_available(kMergeRight));
  }
  // Slower car 60 m behind on the left: d* = 10 + 1.5 22 + 22 (22 - 25) / (2 sqrt 15) = 34.5 m,
  // braking 3 (34.5 / 60)^2 = 0.99. A car 80 m ahead on the right: d* = 47.5 m for us,
  // 3 (47.5 / 80)^2 = 1.06. Both fit MOBIL's 2 m/s^2; a stricter 0.5 m/s^2 turns both down.
  for (double limit : {2.0, 0.5}) {
    Config c = empty_road(3);
    c.merge_safe_braking = limit;
    Road r(c);
    place_ego(r, 1);
    r.add(0, -60, 22, 22);
    r.add(2, 80, 25, 25);
    r.sim.refresh();
    EXPECT_EQ(r.sim.skill_available(kMergeLeft), limit > 1) << limit;
    EXPECT_EQ(r.sim.skill_available(kMergeRight), limit > 1) << limit;
    // Far above the speed limit on an empty lane is no reason to stay out of it.
    r.sim.vehicles()[0].speed = 38;
    r.sim.vehicles().resize(1);
    r.sim.refresh();
    EXPECT_TRUE(r.sim.skill_available(kMergeLeft)) << limit;
  }
}

TEST(Mobil, LaneChangeHappensAndEndsOnTheNewLane) {
  Road r(empty_road(2));
  r.park_ego(-1000, 1);
  const int me = r.add(1, 0, 25, 30);
  r.add(1, 30, 18, 18);
  r.sim.vehicles()[me].timer = 0.99;  // decides on the next frames
  r.sim.refresh();
  for (int f = 0; f < 3; ++f) r.sim.frame();
  EXPECT_EQ(r.sim.vehicles()[me].target_lane, 0);
  for (int f = 0; f < 150; ++f) r.sim.frame();
  EXPECT_EQ(r.sim.vehicles()[me].lane, 0);
  EXPECT_NEAR(r.sim.vehicles()[me].y, 0.0, 0.05);
  EXPECT_FALSE(r.sim.vehicles()[me].crashed);
}

TEST(Lanes, ClosestLaneAndNeighbourMask) {
  Sim sim(empty_road(4));
  EXPECT_EQ(sim.closest_lane(0.0), 0);
  EXPECT_EQ(sim.closest_lane(1.9), 0);
  EXPECT_EQ(sim.closest_lane(2.0), 0);  // a tie goes to the lower index, as in highway-env
  EXPECT_EQ(sim.closest_lane(2.1), 1);
  EXPECT_EQ(sim.closest_lane(-7.0), 0);
  EXPECT_EQ(sim.closest_lane(100.0), 3);
  EXPECT_EQ(sim.lane_mask(4.0), 0b0010u);
  EXPECT_EQ(sim.lane_mask(5.0), 0b0110u);  // within 3 m of lanes 1 and 2
  EXPECT_EQ(sim.lane_mask(6.0), 0b0110u);
  EXPECT_EQ(sim.lane_mask(3.0), 0b0011u);
}

TEST(Lanes, EgoLaneIndexFollowsItsPosition) {
  Config cfg = empty_road(3);
  cfg.vehicles_count = 0;
  Sim sim(cfg);
  Vehicle& e = sim.vehicles()[0];
  e.y = 0, e.heading = 0, e.speed = 20;
  sim.refresh();
  std::vector<int> lanes;
  // Steer right for a while: the index goes 0 -> 1 once y passes 2 m.
  for (int f = 0; f < 40; ++f) {
    sim.set_ego_action(0, f < 10 ? 0.1 : (f < 20 ? -0.1 : 0.0));
    sim.frame();
    const double y = sim.vehicles()[0].y;
    EXPECT_EQ(sim.vehicles()[0].lane, y > 2.0 ? (y > 6.0 ? 2 : 1) : 0);
    lanes.push_back(sim.vehicles()[0].lane);
  }
  EXPECT_EQ(lanes.front(), 0);
  EXPECT_GE(lanes.back(), 1);
}

TEST(Spawning, GapsSpeedsAndOrderFollowHighwayEnv) {
  Config cfg;  // 4 lanes, 50 cars, density 1, ego spacing 2
  Sim sim(cfg);
  for (uint64_t seed : {1u, 2u, 3u}) {
    sim.reset(seed);
    const auto& v = sim.vehicles();
    ASSERT_EQ(v.size(), 51u);
    const double k = std::exp(-5.0 / 40.0 * 4);
    const double ego_gap = 2 * (12 + 25) * k;
    EXPECT_GE(v[0].x, 3.9 * ego_gap - 1e-9);
    EXPECT_LE(v[0].x, 4.1 * ego_gap + 1e-9);
    EXPECT_EQ(v[0].speed, 25);
    double x_max = v[0].x;
    for (size_t i = 1; i < v.size(); ++i) {
      EXPECT_GE(v[i].speed, 21);
      EXPECT_LE(v[i].speed, 24);
      EXPECT_EQ(v[i].target_speed, v[i].speed);
      EXPECT_GE(v[i].delta, 3.5);
      EXPECT_LE(v[i].delta, 4.5);
      const double gap = (12 + v[i].speed) * k;
      EXPECT_GE(v[i].x - x_max, 0.9 * gap - 1e-9) << "car " << i;
      EXPECT_LE(v[i].x - x_max, 1.1 * gap + 1e-9) << "car " << i;
      EXPECT_GT(v[i].x, v[0].x);  // all traffic starts ahead of the ego
      x_max = std::max(x_max, v[i].x);
    }
  }
  // Density halves the gaps.
  cfg.vehicles_density = 2;
  Sim dense(cfg);
  dense.reset(1);
  const auto& d = dense.vehicles();
  const double gap1 = d[2].x - d[1].x, unit = (12 + d[2].speed) * std::exp(-0.5) / 2;
  EXPECT_GE(gap1, 0.9 * unit - 1e-9);
  EXPECT_LE(gap1, 1.1 * unit + 1e-9);
}
