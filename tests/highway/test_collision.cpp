// Exact rectangle tests (overlapping, touching, rotated, swept), FCL against the separating-axis
// test, and independence from the culling variant and from the order pairs come in.
#include <gtest/gtest.h>

#include <cmath>

#include "collision.hpp"
#include "highway_sim.hpp"

using namespace highway;

namespace {
constexpr double kPi = 3.14159265358979323846;
Rect car(double x, double y, double heading = 0) { return Rect{x, y, heading, 5.0, 2.0}; }
}  // namespace

TEST(Rectangles, OverlappingSeparatedAndTouching) {
  FclNarrowphase fcl;
  EXPECT_TRUE(sat_test(car(0, 0), car(4, 0), 0, 0, 0, 0).intersecting);
  EXPECT_TRUE(fcl.intersecting(car(0, 0), car(4, 0)));
  EXPECT_FALSE(sat_test(car(0, 0), car(6, 0), 0, 0, 0, 0).intersecting);
  EXPECT_FALSE(fcl.intersecting(car(0, 0), car(6, 0)));
  // Side by side in adjacent lanes (4 m apart): never touching.
  EXPECT_FALSE(sat_test(car(0, 0), car(0, 4), 0, 0, 0, 0).intersecting);
  EXPECT_FALSE(fcl.intersecting(car(0, 0), car(0, 4)));
  // Bumper to bumper: highway-env counts an interval distance of 0 as intersecting.
  EXPECT_TRUE(sat_test(car(0, 0), car(5, 0), 0, 0, 0, 0).intersecting);
  EXPECT_TRUE(sat_test(car(0, 0), car(0, 2), 0, 0, 0, 0).intersecting);
  // 1 mm apart is apart, 1 mm overlap is a crash, for both tests.
  EXPECT_FALSE(sat_test(car(0, 0), car(5.001, 0), 0, 0, 0, 0).intersecting);
  EXPECT_FALSE(fcl.intersecting(car(0, 0), car(5.001, 0)));
  EXPECT_TRUE(sat_test(car(0, 0), car(4.999, 0), 0, 0, 0, 0).intersecting);
  EXPECT_TRUE(fcl.intersecting(car(0, 0), car(4.999, 0)));
}

TEST(Rectangles, RotatedIsExactNotAnAabbTest) {
  FclNarrowphase fcl;
  // b turned 45 degrees: its AABB reaches 2.475 m from its centre. At x = 4.95 the AABBs overlap
  // but the rectangles miss by 0.025 m along b's width axis; at x = 4.90 they overlap.
  EXPECT_FALSE(sat_test(car(0, 0), car(4.95, 0, kPi / 4), 0, 0, 0, 0).intersecting);
  EXPECT_FALSE(fcl.intersecting(car(0, 0), car(4.95, 0, kPi / 4)));
  EXPECT_TRUE(sat_test(car(0, 0), car(4.90, 0, kPi / 4), 0, 0, 0, 0).intersecting);
  EXPECT_TRUE(fcl.intersecting(car(0, 0), car(4.90, 0, kPi / 4)));
  // Perpendicular: b across a's nose.
  EXPECT_TRUE(fcl.intersecting(car(0, 0), car(0, 2.5, kPi / 2)));
  EXPECT_FALSE(fcl.intersecting(car(0, 0), car(0, 3.6, kPi / 2)));
  EXPECT_FALSE(sat_test(car(0, 0), car(0, 3.6, kPi / 2), 0, 0, 0, 0).intersecting);
}

TEST(Rectangles, FclAgreesWithTheSeparatingAxisTest) {
  Rng rng(11);
  FclNarrowphase fcl;
  int hits = 0, checked = 0;
  for (int i = 0; i < 3000; ++i) {
    const Rect a = car(0, 0, rng.uniform(-kPi, kPi));
    const Rect b = car(rng.uniform(-7, 7), rng.uniform(-5, 5), rng.uniform(-kPi, kPi));
    const bool s = sat_test(a, b, 0, 0, 0, 0).intersecting;
    // Skip near-touching pairs (within 1 micrometre), where rounding may decide.
    const bool s_in = sat_test(car(a.x, a.y, a.heading), Rect{b.x, b.y, b.heading, 5.000002, 2.000002}, 0, 0, 0, 0).intersecting;
    const bool s_out = sat_test(a, Rect{b.x, b.y, b.heading, 4.999998, 1.999998}, 0, 0, 0, 0).intersecting;
    if (s_in != s_out) continue;
    ++checked;
    hits += s;
    EXPECT_EQ(fcl.intersecting(a, b), s) << "pair " << i;
  }
  EXPECT_GT(checked, 2900);
  EXPECT_GT(hits, 300);
  EXPECT_LT(hits, checked - 300);
}

TEST(Rectangles, SweptTestAndPushApart) {
  // a moves 2 m towards b, which is 1.5 m away: will intersect, not yet intersecting.
  const SatResult r = sat_test(car(0, 0), car(6.5, 0), 2, 0, 0, 0);
  EXPECT_FALSE(r.intersecting);
  EXPECT_TRUE(r.will_intersect);
  // The translation pushes a away from b (negative x) by the smallest overlap of the swept
  // intervals (0.5 m on the x axis).
  EXPECT_NEAR(r.tx, -0.5, 1e-12);
  EXPECT_NEAR(r.ty, 0.0, 1e-12);
  // Moving apart: nothing.
  const SatResult s = sat_test(car(0, 0), car(6.5, 0), -2, 0, 0, 0);
  EXPECT_FALSE(s.will_intersect);
  // Only relative motion matters.
  const SatResult t = sat_test(car(0, 0), car(6.5, 0), 5, 0, 3, 0);
  EXPECT_TRUE(t.will_intersect);
  EXPECT_NEAR(t.tx, -0.5, 1e-12);
}

TEST(Culling, VariantsGiveIdenticalEpisodes) {
  // A dense, collision-rich configuration: every culling variant must reproduce the same
  // trajectory bit for bit (the fingerprint of the save blob ignores the variant).
  Config c;
  c.vehicles_count = 40;
  c.vehicles_density = 2.5;
  c.duration = 8;
  c.offroad_terminal = false;
  std::vector<std::vector<uint8_t>> blobs;
  int crashes = 0;
  for (Culling cull : {Culling::Sweep, Culling::FclBroadphase, Culling::AllPairs}) {
    c.collision_culling = cull;
    Sim sim(c);
    sim.reset(5);
    Rng rng(3);
    for (uint32_t t = 0; t < c.max_episode_steps(); ++t) sim.step(rng.uniform(-1, 1), rng.uniform(-0.2, 0.2));
    for (const auto& v : sim.vehicles()) crashes += v.crashed;
    blobs.push_back(sim.save());
  }
  EXPECT_GT(crashes, 0) << "the scenario should contain collisions";
  EXPECT_EQ(blobs[0], blobs[1]);
  EXPECT_EQ(blobs[0], blobs[2]);
}

TEST(Culling, ResultDoesNotDependOnVehicleOrder) {
  // Three cars in a pile-up; relabelling the traffic (a different report order of the pairs)
  // must give the same physical outcome.
  auto run = [](const std::vector<int>& perm) {
    Config c;
    c.lanes_count = 2;
    c.vehicles_count = 3;
    Sim sim(c);
    auto& v = sim.vehicles();
    v.resize(1);
    v[0].x = -500, v[0].y = 4, v[0].speed = 0;
    const double xs[3] = {0, 5.8, 11.4}, speeds[3] = {30, 20, 10};
    v.resize(4);
    for (int k = 0; k < 3; ++k) {
      Vehicle& c2 = v[1 + perm[k]];
      c2 = Vehicle{};
      c2.x = xs[k], c2.y = 0, c2.speed = speeds[k], c2.target_speed = speeds[k];
      c2.enable_lane_change = 0;
    }
    sim.refresh();
    for (int f = 0; f < 6; ++f) sim.frame();
    std::vector<Vehicle> out(3);
    for (int k = 0; k < 3; ++k) out[k] = v[1 + perm[k]];
    return out;
  };
  const auto a = run({0, 1, 2}), b = run({2, 0, 1}), d = run({1, 2, 0});
  int crashed = 0;
  for (int k = 0; k < 3; ++k) {
    crashed += a[k].crashed;
    for (const auto* o : {&b, &d}) {
      EXPECT_EQ(a[k].x, (*o)[k].x) << k;
      EXPECT_EQ(a[k].y, (*o)[k].y) << k;
      EXPECT_EQ(a[k].speed, (*o)[k].speed) << k;
      EXPECT_EQ(a[k].crashed, (*o)[k].crashed) << k;
    }
  }
  EXPECT_GE(crashed, 2);
}
