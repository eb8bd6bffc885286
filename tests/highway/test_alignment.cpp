// Alignment with highway-env: the golden traces of scripts/highway_traces.py (the real
// highway-env, recorded in tests/highway/traces) replayed in our simulation with compat
// "highway-env". One test per model, each restarting from highway-env's own states so that a
// failure names the part; then whole episodes from the initial scene, driven by the recorded
// actions. Every failure prints the first divergence: trace, step, car and quantity.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "highway_sim.hpp"

using namespace highway;
using json = nlohmann::json;

namespace {

// Positions, speeds and headings must agree to this (the target, over the whole episode).
constexpr double kTol = 1e-6;

struct Trace {
  std::string name;
  json j;
};

const std::vector<Trace>& traces() {
  static const std::vector<Trace> all = [] {
    std::vector<Trace> out;
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(HIGHWAY_TRACE_DIR))
      if (e.path().extension() == ".json" && e.path().filename() != "manifest.json") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      std::ifstream in(f);
      out.push_back({f.filename().string(), json::parse(in)});
    }
    return out;
  }();
  return all;
}

// Our configuration for a trace: its "ours" block (the env.highway keys that reproduce the
// highway-env configuration it was recorded with).
Config config_of(const json& t) {
  const json& o = t.at("config").at("ours");
  Config c;
  for (const auto& [key, v] : o.items()) {
    if (key == "compat") c.compat = v == "highway-env" ? Compat::HighwayEnv : Compat::None;
    else if (key == "observation") c.observation = v == "kinematics" ? ObsKind::Kinematics : ObsKind::Relational;
    else if (key == "lanes_count") c.lanes_count = v;
    else if (key == "vehicles_count") c.vehicles_count = v;
    else if (key == "simulation_frequency") c.simulation_frequency = v;
    else if (key == "policy_frequency") c.policy_frequency = v;
    else if (key == "duration") c.duration = v;
    else if (key == "offroad_terminal") c.offroad_terminal = v;
    else if (key == "other_vehicles_check_collisions") c.other_vehicles_check_collisions = v;
    else if (key == "ego_speed_range") c.ego_speed_range[0] = v[0], c.ego_speed_range[1] = v[1];
    else if (key == "ego_spacing") c.ego_spacing = v;
    else ADD_FAILURE() << "trace config key " << key << " is not mapped by the test";
  }
  return c;
}

// The trace's cars at reset (fixed parameters and initial state).
std::vector<Vehicle> scene_of(const json& t) {
  std::vector<Vehicle> cars;
  for (const json& s : t.at("scene")) {
    Vehicle v;
    v.is_ego = s.at("ego").get<int>();
    v.x = s.at("x"), v.y = s.at("y"), v.heading = s.at("heading"), v.speed = s.at("speed");
    v.lane = s.at("lane"), v.target_lane = s.at("target_lane");
    v.target_speed = s.at("target_speed"), v.delta = s.at("delta"), v.timer = s.at("timer");
    v.enable_lane_change = s.at("enable_lane_change").get<int>();
    v.check_collisions = s.at("check_collisions").get<int>();
    cars.push_back(v);
  }
  return cars;
}

// A recorded state row: x, y, heading, speed, crashed, lane, target lane, timer.
void apply_state(Vehicle& v, const json& r) {
  v.x = r[0], v.y = r[1], v.heading = r[2], v.speed = r[3];
  v.crashed = r[4].get<int>();
  v.lane = r[5], v.target_lane = r[6];
  if (!v.is_ego) v.timer = r[7];
}

// The state every car decided on in step k (the scene, or the state after step k - 1).
std::vector<Vehicle> state_before(const json& t, size_t k) {
  std::vector<Vehicle> cars = scene_of(t);
  if (k > 0) {
    const json& after = t.at("steps")[k - 1].at("after");
    for (size_t i = 0; i < cars.size(); ++i) apply_state(cars[i], after[i]);
  }
  return cars;
}

// The first place two runs differ; `where` names it.
struct Divergence {
  bool found = false;
  std::string where;
  double ours = 0, theirs = 0;
  void check(bool bad, const std::string& w, double o, double t) {
    if (bad && !found) found = true, where = w, ours = o, theirs = t;
  }
  void near(double o, double t, double tol, const std::string& w) {
    check(!(std::abs(o - t) <= tol), w, o, t);
  }
  std::string str() const {
    std::ostringstream s;
    s.precision(17);
    s << where << ": ours " << ours << ", highway-env " << theirs << " (difference " << std::abs(ours - theirs) << ")";
    return s.str();
  }
};

std::string at(const Trace& t, size_t step, size_t car, const char* what) {
  return t.name + " step " + std::to_string(step) + " car " + std::to_string(car) + " " + what;
}

// Compare every car's state with a recorded row set.
void compare_cars(const Trace& t, size_t step, const std::vector<Vehicle>& ours, const json& rows, Divergence& d) {
  for (size_t i = 0; i < ours.size() && !d.found; ++i) {
    const Vehicle& v = ours[i];
    const json& r = rows[i];
    d.near(v.x, r[0], kTol, at(t, step, i, "x"));
    d.near(v.y, r[1], kTol, at(t, step, i, "y"));
    d.near(v.heading, r[2], kTol, at(t, step, i, "heading"));
    d.near(v.speed, r[3], kTol, at(t, step, i, "speed"));
    d.check(v.crashed != r[4].get<int>(), at(t, step, i, "crashed"), v.crashed, r[4].get<double>());
    d.check(v.lane != r[5].get<int>(), at(t, step, i, "lane"), v.lane, r[5].get<double>());
    if (!v.is_ego)  // highway-env's continuous ego has no target lane (the trace has its lane)
      d.check(v.target_lane != r[6].get<int>(), at(t, step, i, "target lane"), v.target_lane, r[6].get<double>());
    if (!v.is_ego) d.near(v.timer, r[7], kTol, at(t, step, i, "MOBIL timer"));
  }
}

// A sim for the trace's configuration standing in the given state.
struct Replay {
  Sim sim;
  explicit Replay(const Trace& t) : sim(config_of(t.j)) { sim.load_scene(scene_of(t.j)); }
  void stand(const std::vector<Vehicle>& cars) {
    sim.vehicles() = cars;
    sim.refresh();
  }
};

}  // namespace

TEST(HighwayEnvAlignment, TracesArePresent) {
  // A few dozen traces of both configurations, each of several steps.
  ASSERT_GE(traces().size(), 24u) << "traces in " << HIGHWAY_TRACE_DIR;
  for (const Trace& t : traces()) {
    EXPECT_GE(t.j.at("steps").size(), 5u) << t.name;
    EXPECT_EQ(t.j.at("scene").size(), static_cast<size_t>(config_of(t.j).vehicles_count) + 1) << t.name;
  }
}

TEST(HighwayEnvAlignment, LoadSceneRejectsScenesWithoutOneEgo) {
  Config c;
  c.vehicles_count = 2;
  Sim sim(c);
  Vehicle ego, car;
  ego.is_ego = 1;
  EXPECT_THROW(sim.load_scene({}), std::invalid_argument);
  EXPECT_THROW(sim.load_scene({car, ego}), std::invalid_argument);
  EXPECT_THROW(sim.load_scene({ego, car, ego}), std::invalid_argument);
  car.x = 30, car.y = 4;
  sim.load_scene({ego, car});
  EXPECT_EQ(sim.vehicles().size(), 2u);
  EXPECT_EQ(sim.vehicles()[1].lane, 1);  // lanes recomputed from y
  EXPECT_EQ(sim.steps(), 0u);
}

// One of the cars' per-frame decisions alone: from highway-env's state at the start of every
// step, with its target lanes (MOBIL's output), `ours(sim, car, lane)` for every moving car
// against the recorded decision's element `field`, to `tol` (relative above 1). Returns the
// number compared; `worst` gets the largest difference.
template <class Ours>
size_t compare_decisions(size_t field, double tol, const char* what, Ours ours, double& worst) {
  size_t compared = 0;
  worst = 0;
  for (const Trace& t : traces()) {
    Replay r(t);
    Divergence d;
    for (size_t k = 0; k < t.j.at("steps").size() && !d.found; ++k) {
      std::vector<Vehicle> cars = state_before(t.j, k);
      const json& dec = t.j.at("steps")[k].at("decision");
      for (size_t i = 0; i < cars.size(); ++i) cars[i].target_lane = dec[i][2];
      r.stand(cars);
      for (size_t i = 1; i < cars.size(); ++i) {
        if (cars[i].crashed) continue;  // a crashed car takes no decision
        const double o = ours(r.sim, static_cast<int32_t>(i), cars[i].target_lane), ref = dec[i][field];
        worst = std::max(worst, std::abs(o - ref));
        d.near(o, ref, tol * std::max(1.0, std::abs(ref)), at(t, k, i, what));
        ++compared;
      }
    }
    EXPECT_FALSE(d.found) << d.str();
  }
  return compared;
}

// IDM alone: every moving car's acceleration.
TEST(HighwayEnvAlignment, IdmAcceleration) {
  double worst = 0;
  const size_t compared = compare_decisions(0, 1e-9, "IDM acceleration",
                                            [](Sim& sim, int32_t car, int32_t) { return sim.idm_command(car); }, worst);
  std::printf("IDM: %zu accelerations compared, largest difference %.3g m/s^2\n", compared, worst);
  EXPECT_GT(compared, 10000u);
}

// The steering controller alone: from the same states, every moving car's steering angle.
TEST(HighwayEnvAlignment, SteeringController) {
  double worst = 0;
  const size_t compared = compare_decisions(
      1, 1e-12, "steering angle",
      [](Sim& sim, int32_t car, int32_t lane) { return std::atan(sim.idm_steering_tan(car, lane)); }, worst);
  std::printf("steering: %zu angles compared, largest difference %.3g rad\n", compared, worst);
  EXPECT_GT(compared, 10000u);
}

// MOBIL alone: from highway-env's state at the start of every step (its timers and target
// lanes), the cars decide in list order as highway-env's road.act does; the target lanes after.
TEST(HighwayEnvAlignment, MobilLaneChanges) {
  size_t decided = 0, changes = 0, aborts = 0;
  for (const Trace& t : traces()) {
    Replay r(t);
    Divergence d;
    for (size_t k = 0; k < t.j.at("steps").size() && !d.found; ++k) {
      const std::vector<Vehicle> cars = state_before(t.j, k);
      const json& dec = t.j.at("steps")[k].at("decision");
      r.stand(cars);
      for (size_t i = 1; i < cars.size(); ++i) {
        Vehicle& c = r.sim.vehicles()[i];
        if (c.crashed || !c.enable_lane_change) continue;
        const int32_t before = c.target_lane;
        const bool timed = c.lane == c.target_lane && c.timer > 1.0;
        r.sim.change_lane_policy(static_cast<int32_t>(i));
        decided += timed;
        if (c.target_lane != before) ++(before == c.lane ? changes : aborts);
        d.check(c.target_lane != dec[i][2].get<int>(), at(t, k, i, "MOBIL target lane"), c.target_lane,
                dec[i][2].get<double>());
      }
    }
    EXPECT_FALSE(d.found) << d.str();
  }
  std::printf("MOBIL: %zu timed decisions, %zu lane changes started, %zu aborted, all as highway-env's\n", decided,
              changes, aborts);
  EXPECT_GT(decided, 1000u);
  EXPECT_GE(changes, 10u);  // the decisions include lane changes, not only "stay"
}

// The ego's bicycle model alone: the ego by itself, driven by the recorded actions over the
// whole trace, until highway-env's ego is first touched by a collision.
TEST(HighwayEnvAlignment, EgoBicycle) {
  size_t steps = 0, full = 0;
  for (const Trace& t : traces()) {
    Config c = config_of(t.j);
    c.vehicles_count = 0;
    Sim sim(c);
    sim.load_scene({scene_of(t.j)[0]});
    Divergence d;
    const json& st = t.j.at("steps");
    size_t k = 0;
    for (; k < st.size() && !d.found; ++k) {
      if (st[k].at("crashed").get<int>()) break;  // from here on a push or the crash brake acts
      sim.step(st[k].at("action")[0], st[k].at("action")[1]);
      const Vehicle& e = sim.ego();
      const json& r = st[k].at("after")[0];
      d.near(e.x, r[0], kTol, at(t, k, 0, "x"));
      d.near(e.y, r[1], kTol, at(t, k, 0, "y"));
      d.near(e.heading, r[2], kTol, at(t, k, 0, "heading"));
      d.near(e.speed, r[3], kTol, at(t, k, 0, "speed"));
      d.check(e.lane != r[5].get<int>(), at(t, k, 0, "lane"), e.lane, r[5].get<double>());
    }
    steps += k;
    full += k == st.size();
    EXPECT_FALSE(d.found) << d.str();
  }
  std::printf("ego bicycle: %zu policy steps matched, %zu traces uncrashed to the end\n", steps, full);
  EXPECT_GE(full, 8u);
}

// Collisions alone: highway-env's rectangle tests (every hit and some near misses) on our
// separating-axis test; and FCL's narrowphase, which the default mode uses for "intersecting
// now", on the same pairs. Rectangles that touch to within 1e-9 m (their answer flips when both
// grow or shrink by 1e-9 m) are ties: numpy's sin / cos (SIMD, not the C library's) differ from
// ours in the last bit, and that decides a touch; they are counted, not compared.
TEST(HighwayEnvAlignment, Collisions) {
  size_t tests = 0, hits = 0, fcl_disagree = 0, fcl_disagree_clear = 0, ties = 0;
  FclNarrowphase fcl;
  for (const Trace& t : traces()) {
    Divergence d;
    for (const json& c : t.j.at("checks")) {
      const json &a = c.at("state_a"), &b = c.at("state_b");
      const double dt = c.at("dt");
      const Rect ra{a[0], a[1], a[2], k::kLength, k::kWidth}, rb{b[0], b[1], b[2], k::kLength, k::kWidth};
      const double va = a[3], vb = b[3], ha = a[2], hb = b[2];
      const SatResult r = sat_test(ra, rb, va * std::cos(ha) * dt, va * std::sin(ha) * dt, vb * std::cos(hb) * dt,
                                   vb * std::sin(hb) * dt, true);
      const std::string where = t.name + " frame " + std::to_string(c.at("frame").get<int>()) + " cars " +
                                std::to_string(c.at("a").get<int>()) + "-" + std::to_string(c.at("b").get<int>());
      const auto sized = [&](const Rect& q, double grow) {
        return Rect{q.x, q.y, q.heading, q.length + grow, q.width + grow};
      };
      const bool tie = sat_test(sized(ra, 1e-9), sized(rb, 1e-9), 0, 0, 0, 0, true).intersecting !=
                       sat_test(sized(ra, -1e-9), sized(rb, -1e-9), 0, 0, 0, 0, true).intersecting;
      ties += tie;
      if (!tie) d.check(r.intersecting != c.at("intersecting").get<int>(), where + " intersecting", r.intersecting,
              c.at("intersecting").get<double>());
      d.check(r.will_intersect != c.at("will_intersect").get<int>(), where + " will intersect", r.will_intersect,
              c.at("will_intersect").get<double>());
      if (r.will_intersect) {
        d.near(r.tx, c.at("translation")[0], 1e-12, where + " translation x");
        d.near(r.ty, c.at("translation")[1], 1e-12, where + " translation y");
      }
      const bool fcl_differs = fcl.intersecting(ra, rb) != r.intersecting;
      fcl_disagree += fcl_differs;
      fcl_disagree_clear += fcl_differs && !tie;
      hits += r.will_intersect;
      ++tests;
    }
    EXPECT_FALSE(d.found) << d.str();
  }
  std::printf("collisions: %zu rectangle tests, %zu hits, %zu touching ties; FCL disagrees with the separating-axis "
              "test on %zu (%zu of them not ties)\n", tests, hits, ties, fcl_disagree, fcl_disagree_clear);
  EXPECT_GT(hits, 20u);
  EXPECT_GT(tests - hits, 100u);
  EXPECT_EQ(fcl_disagree_clear, 0u);  // the default mode's narrowphase agrees wherever the answer is not a tie
}

// The observations alone: from highway-env's state after every step, our Kinematics rows (the
// trace has highway-env's float32 observation) and the relational rows (computed by the script
// from highway-env's neighbour search), tail included.
TEST(HighwayEnvAlignment, Observations) {
  size_t compared = 0;
  for (const Trace& t : traces()) {
    for (ObsKind kind : {ObsKind::Kinematics, ObsKind::Relational}) {
      Config c = config_of(t.j);
      c.observation = kind;
      Sim sim(c);
      sim.load_scene(scene_of(t.j));
      const std::vector<Vehicle> scene = scene_of(t.j);
      Divergence d;
      const json& st = t.j.at("steps");
      for (size_t k = 0; k < st.size() && !d.found; ++k) {
        std::vector<Vehicle> cars = scene;
        for (size_t i = 0; i < cars.size(); ++i) apply_state(cars[i], st[k].at("after")[i]);
        sim.vehicles() = cars;
        sim.refresh();
        double o[kObsDim];
        sim.observe(o);
        const json& ref = st[k].at(kind == ObsKind::Kinematics ? "obs_kinematics" : "obs_relational");
        const size_t n = kind == ObsKind::Kinematics ? 25 : kObsDim;  // highway-env's has no tail
        ASSERT_EQ(ref.size(), n) << t.name;
        for (size_t f = 0; f < n; ++f) {
          // float32 in highway-env's Kinematics observation: 2^-24 relative
          const double tol = kind == ObsKind::Kinematics ? 1e-7 : 1e-9;
          d.near(o[f], ref[f], tol, t.name + " step " + std::to_string(k) + " " + sim.feature_names()[f]);
        }
        ++compared;
      }
      EXPECT_FALSE(d.found) << d.str();
    }
  }
  std::printf("observations: %zu compared (Kinematics and relational)\n", compared);
}

// Whole episodes: the initial scene, the recorded actions, every car, the observation, the
// reward and the episode's end, step by step. Returns the policy steps matched per trace and
// each trace's first divergence ("" when it matched to the end).
namespace {

struct EpisodeReplay {
  size_t matched = 0, total = 0, exact = 0;
  std::vector<std::string> divergences;
};

EpisodeReplay replay_episodes(Compat compat) {
  EpisodeReplay out;
  for (const Trace& t : traces()) {
    Config c = config_of(t.j);
    c.compat = compat;
    if (compat == Compat::None) c.ego_speed_range[0] = 0;  // our default (the trace's [-40, 40] needs compat)
    Sim sim(c);
    sim.load_scene(scene_of(t.j));
    Divergence d;
    const json& st = t.j.at("steps");
    size_t k = 0;
    for (; k < st.size(); ++k) {
      const StepOut res = sim.step(st[k].at("action")[0], st[k].at("action")[1]);
      const std::string step = t.name + " step " + std::to_string(k);
      compare_cars(t, k, sim.vehicles(), st[k].at("after"), d);
      double o[kObsDim];
      sim.observe(o);
      for (size_t f = 0; f < 25 && !d.found; ++f)
        d.near(o[f], st[k].at("obs_kinematics")[f], 1e-7, step + " observation " + sim.feature_names()[f]);
      d.near(res.reward, st[k].at("reward"), 1e-9, step + " reward");
      d.check(res.terminated != st[k].at("terminated").get<int>(), step + " terminated", res.terminated,
              st[k].at("terminated").get<double>());
      const bool truncated = sim.steps() >= c.max_episode_steps();
      d.check(truncated != st[k].at("truncated").get<int>(), step + " truncated", truncated,
              st[k].at("truncated").get<double>());
      if (d.found) break;
    }
    out.matched += k;
    out.total += st.size();
    out.exact += !d.found;
    out.divergences.push_back(d.found ? "matched " + std::to_string(k) + " of " + std::to_string(st.size()) +
                                            " steps; first divergence " + d.str()
                                      : "");
  }
  return out;
}

}  // namespace

TEST(HighwayEnvAlignment, WholeEpisodes) {
  const EpisodeReplay r = replay_episodes(Compat::HighwayEnv);
  for (const std::string& d : r.divergences) EXPECT_EQ(d, "");
  std::printf("whole episodes (compat highway-env): %zu of %zu policy steps matched to %g, %zu of %zu traces to the "
              "end\n", r.matched, r.total, kTol, r.exact, traces().size());
}

// Our default behaviour differs where README.md says it does: the same replays without compat
// part from highway-env, in the traces where a documented difference acts.
TEST(HighwayEnvAlignment, DefaultModeDiffersWhereDocumented) {
  const EpisodeReplay r = replay_episodes(Compat::None);
  for (const std::string& d : r.divergences)
    if (!d.empty()) std::printf("  default mode: %s\n", d.c_str());
  std::printf("whole episodes (default): %zu of %zu policy steps matched, %zu of %zu traces to the end\n", r.matched,
              r.total, r.exact, traces().size());
  EXPECT_LT(r.exact, traces().size());
  EXPECT_LT(r.matched, r.total);
}

// ---------------------------------------------------------------- distributions
// Where traces cannot match (spawning: numpy's generator against ours), the statistics of many
// seeded episodes: scripts/highway_distribution.py's summary of highway-env (in
// tests/highway/distribution) against the same statistics of our simulation (compat
// "highway-env"), per configuration, policy (zero / uniform random) and quantity.

namespace {

constexpr const char* kQuantities[] = {"crashed", "length", "traffic_speed", "lane_change_rate", "ego_forward_speed"};
constexpr size_t kQuantityCount = std::size(kQuantities);

// One episode's values of kQuantities, as the script measures them.
std::array<double, kQuantityCount> our_episode(Sim& sim, bool random, uint64_t seed) {
  sim.reset(seed);
  std::mt19937_64 rng(1000000 + seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const auto& v = sim.vehicles();
  const size_t n = v.size();
  std::vector<int32_t> lanes(n);
  for (size_t i = 0; i < n; ++i) lanes[i] = v[i].lane;
  double changes = 0, speed = 0, forward = 0;
  bool crashed = false;
  uint32_t steps = 0;
  for (;;) {
    double a0 = 0, a1 = 0;
    if (random) a0 = u(rng), a1 = u(rng);
    const StepOut out = sim.step(a0, a1);
    ++steps;
    double s = 0;
    for (size_t i = 1; i < n; ++i) {
      changes += v[i].lane != lanes[i];
      lanes[i] = v[i].lane;
      s += v[i].speed;
    }
    speed += s / static_cast<double>(n - 1);
    forward += v[0].speed * std::cos(v[0].heading);
    crashed = crashed || v[0].crashed;
    if (out.terminated || steps >= sim.config().max_episode_steps()) break;
  }
  const double seconds = steps / sim.config().policy_frequency;
  return {crashed ? 1.0 : 0.0, static_cast<double>(steps), speed / steps, changes / ((n - 1) * seconds),
          forward / steps};
}

}  // namespace

TEST(HighwayEnvDistribution, ZeroAndRandomPoliciesMatchHighwayEnv) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(HIGHWAY_DISTRIBUTION_DIR))
    if (e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty()) << "no summaries in " << HIGHWAY_DISTRIBUTION_DIR;
  // Every comparison is a two-sample z test; over the whole family the chance that equal
  // distributions fail any is held at 5 % (Bonferroni), so each is tested at 5 % / count.
  size_t count = 0;
  std::vector<json> summaries;
  for (const auto& f : files) {
    std::ifstream in(f);
    summaries.push_back(json::parse(in));
    count += summaries.back().at("policies").size() * kQuantityCount;
  }
  // Two-sided quantile of the normal distribution at 0.05 / count, by bisection on erfc.
  const double alpha = 0.05 / static_cast<double>(count);
  double lo = 0, hi = 10;
  for (int it = 0; it < 100; ++it) {
    const double mid = (lo + hi) / 2;
    (std::erfc(mid / std::sqrt(2.0)) > alpha ? lo : hi) = mid;
  }
  const double z_crit = lo;
  size_t beyond_95 = 0;
  for (size_t fi = 0; fi < files.size(); ++fi) {
    const json& sum = summaries[fi];
    Sim sim(config_of(sum));
    const size_t episodes = sum.at("episodes");
    for (const auto& [policy, stats] : sum.at("policies").items()) {
      ASSERT_TRUE(policy == "zero" || policy == "random") << files[fi] << ": policy " << policy;
      std::array<std::vector<double>, kQuantityCount> ours;
      for (size_t e = 0; e < 500; ++e) {
        const auto q = our_episode(sim, policy == "random", e);
        for (size_t k = 0; k < kQuantityCount; ++k) ours[k].push_back(q[k]);
      }
      for (size_t k = 0; k < kQuantityCount; ++k) {
        const std::vector<double>& x = ours[k];
        double m = 0, ss = 0;
        for (double y : x) m += y;
        m /= x.size();
        for (double y : x) ss += (y - m) * (y - m);
        const double se = std::sqrt(ss / (x.size() - 1) / x.size());
        const json& theirs = stats.at(kQuantities[k]);
        const double tm = theirs.at("mean"), tse = theirs.at("se");
        // The crash rate is a proportion: the pooled two-proportion test, which stays defined
        // when one side saw no crash at all (0 of 30 has no spread of its own).
        const double n1 = static_cast<double>(x.size()), n2 = static_cast<double>(episodes);
        const double p = (m * n1 + tm * n2) / (n1 + n2);
        const double pooled = k == 0 ? std::sqrt(p * (1 - p) * (1 / n1 + 1 / n2)) : std::sqrt(se * se + tse * tse);
        const double z = pooled > 0 ? std::abs(m - tm) / pooled : (m == tm ? 0.0 : INFINITY);
        beyond_95 += z > 1.96;
        std::printf("%-10s %-6s %-17s ours %9.4f +- %.4f (500)  highway-env %9.4f +- %.4f (%zu)  z %.2f\n",
                    files[fi].filename().c_str(), policy.c_str(), kQuantities[k], m, 1.96 * se, tm, 1.96 * tse,
                    episodes, z);
        EXPECT_LE(z, z_crit) << files[fi].filename() << " " << policy << " " << kQuantities[k] << ": ours " << m
                             << " +- " << se << ", highway-env " << tm << " +- " << tse;
      }
    }
  }
  std::printf("%zu comparisons, each at z <= %.2f; %zu beyond 1.96\n", count, z_crit, beyond_95);
}
