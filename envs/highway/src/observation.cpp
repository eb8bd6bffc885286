// Observations: the paper's relational R^25 (ego + nearest car ahead, behind, on the left lane,
// on the right lane) or highway-env's distance-sorted Kinematics rows, each followed by the same
// six tail features (l0, l1, heading, lane offset, left / right lane exists).
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "highway_sim.hpp"

namespace highway {

namespace {
constexpr double kPi = 3.14159265358979323846;
double wrap(double x) { return x - 2 * kPi * std::floor((x + kPi) / (2 * kPi)); }
double clampd(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }
const char* kRel[5] = {"ego", "ahead", "behind", "left", "right"};
const char* kKin[5] = {"ego", "v1", "v2", "v3", "v4"};
const char* kFeat[5] = {"present", "x", "y", "vx", "vy"};
}  // namespace

std::vector<std::string> Sim::feature_names() const {
  std::vector<std::string> names;
  const char** rows = cfg_.observation == ObsKind::Relational ? kRel : kKin;
  for (int r = 0; r < 5; ++r)
    for (int f = 0; f < 5; ++f) names.push_back(std::string(rows[r]) + "_" + kFeat[f]);
  for (const char* t : {"l0", "l1", "ego_heading", "lane_offset", "left_lane_exists", "right_lane_exists"})
    names.emplace_back(t);
  return names;
}

std::vector<std::string> Sim::feature_docs() const {
  std::vector<std::string> docs;
  const bool rel = cfg_.observation == ObsKind::Relational;
  const char* who[5] = {"the ego", "the nearest car ahead in the ego's lane(s)", "the nearest car behind in the ego's lane(s)",
                        "the nearest car in the lane to the left", "the nearest car in the lane to the right"};
  for (int r = 0; r < 5; ++r) {
    const std::string w = rel ? who[r] : "car " + std::to_string(r) + " of highway-env's distance-sorted Kinematics rows";
    if (r == 0 || !rel) {
      const std::string v = r == 0 ? "the ego" : w;
      docs.push_back(r == 0 ? "always 1" : "1 = " + w + " is within perception_distance, 0 = no car (the row is 0)");
      docs.push_back(rel ? "always 0: x is measured from the ego" : "x of " + v + ", normalised to [-1, 1]");
      docs.push_back(rel ? "the ego's lateral position, m (lane i's centre at i x lane_width)" : "y of " + v + ", normalised to [-1, 1]");
      docs.push_back(rel ? "the ego's longitudinal speed, m/s" : "vx of " + v + ", normalised to [-1, 1]");
      docs.push_back(rel ? "the ego's lateral speed, m/s" : "vy of " + v + ", normalised to [-1, 1]");
      continue;
    }
    const std::string edge = std::string(r == 2 ? "-" : "+") + "perception_distance / 5 (" + (r == 2 ? "-" : "+") + "40 by default)";
    docs.push_back("1 = " + w + " is within perception_distance, 0 = none (the row then holds a phantom at the edge)");
    docs.push_back("its longitudinal offset from the ego in 5 m units (the ego at 0); none: " + edge + ", the edge of perception");
    docs.push_back("its lateral position, m; none: the ego's" + std::string(r >= 3 ? " plus or minus a lane" : ""));
    docs.push_back("its longitudinal speed, m/s; none: the ego's");
    docs.push_back("its lateral speed, m/s; none: the ego's");
  }
  for (const char* t : {"the ego's lateral position in lane widths (rounded: its lane index, 0 = leftmost)",
                        "the lane the episode started in", "the ego's heading, rad (0 = along the road)",
                        "the ego's offset from its lane's centre, m", "1 = there is a lane to the left",
                        "1 = there is a lane to the right"})
    docs.emplace_back(t);
  return docs;
}

void Sim::feature_bounds(std::vector<double>& low, std::vector<double>& high) const {
  const double inf = std::numeric_limits<double>::infinity();
  low.assign(kObsDim, -inf);
  high.assign(kObsDim, inf);
  for (int r = 0; r < 5; ++r) {
    const int b = 5 * r;
    low[b] = 0, high[b] = 1;
    if (cfg_.observation == ObsKind::Relational) {
      const double xr = cfg_.perception_distance / kXUnit;
      low[b + 1] = -xr, high[b + 1] = xr;
      // y stays unbounded (the ego may leave the road when off-road is not terminal)
      low[b + 3] = low[b + 4] = -k::kMaxSpeed;
      high[b + 3] = high[b + 4] = k::kMaxSpeed;
    } else {
      for (int f = 1; f < 5; ++f) low[b + f] = -1, high[b + f] = 1;
    }
  }
  low[obs::kL1] = 0, high[obs::kL1] = cfg_.lanes_count - 1;
  low[obs::kHeading] = -kPi, high[obs::kHeading] = kPi;
  low[obs::kLeftLane] = low[obs::kRightLane] = 0;
  high[obs::kLeftLane] = high[obs::kRightLane] = 1;
}

void Sim::observe(double* out) const {
  if (cfg_.observation == ObsKind::Relational)
    relational(out);
  else
    kinematics(out);
  tail(out);
}

void Sim::tail(double* out) const {
  const Vehicle& e = v_[0];
  out[obs::kL0] = e.y / cfg_.lane_width;  // continuous: its rounding is the lane index
  out[obs::kL1] = start_lane_;
  out[obs::kHeading] = wrap(e.heading);
  out[obs::kLaneOffset] = e.y - lane_y(e.lane);
  out[obs::kLeftLane] = e.lane > 0 ? 1 : 0;
  out[obs::kRightLane] = e.lane < cfg_.lanes_count - 1 ? 1 : 0;
}

void Sim::relational(double* out) const {
  const Vehicle& e = v_[0];
  const double evx = e.speed * std::cos(e.heading), evy = e.speed * std::sin(e.heading);
  const double range = cfg_.perception_distance;
  const double xr = range / kXUnit;
  auto row = [&](double* r, int32_t id, double phantom_x, double phantom_dy) {
    if (id >= 0 && std::abs(v_[id].x - e.x) <= range) {
      const Vehicle& c = v_[id];
      r[0] = 1;
      r[1] = clampd((c.x - e.x) / kXUnit, -xr, xr);
      r[2] = c.y;
      r[3] = clampd(c.speed * std::cos(c.heading), -k::kMaxSpeed, k::kMaxSpeed);
      r[4] = clampd(c.speed * std::sin(c.heading), -k::kMaxSpeed, k::kMaxSpeed);
    } else {
      // Nobody there: a phantom at the edge of perception, moving with the ego, so that the
      // interval predicates read "far" and "same speed".
      r[0] = 0;
      r[1] = phantom_x;
      r[2] = e.y + phantom_dy;
      r[3] = clampd(evx, -k::kMaxSpeed, k::kMaxSpeed);
      r[4] = clampd(evy, -k::kMaxSpeed, k::kMaxSpeed);
    }
  };
  out[0] = 1;
  out[1] = 0;
  out[2] = e.y;
  out[3] = clampd(evx, -k::kMaxSpeed, k::kMaxSpeed);
  out[4] = clampd(evy, -k::kMaxSpeed, k::kMaxSpeed);
  const int32_t L = e.lane;
  // Ahead / behind: in any lane the ego counts in (two while it straddles a line), so that a
  // car it can run into is always the one it sees.
  row(out + obs::kAhead, front_among(0, e.lane_mask), xr, 0);
  row(out + obs::kBehind, rear_among(0, e.lane_mask), -xr, 0);
  auto nearest = [&](int32_t lane) {
    const int32_t f = front_in(0, lane), r = rear_in(0, lane);
    if (f < 0) return r;
    if (r < 0) return f;
    return std::abs(v_[f].x - e.x) <= std::abs(v_[r].x - e.x) ? f : r;
  };
  row(out + obs::kLeft, L > 0 ? nearest(L - 1) : -1, xr, -cfg_.lane_width);
  row(out + obs::kRight, L + 1 < cfg_.lanes_count ? nearest(L + 1) : -1, xr, cfg_.lane_width);
}

void Sim::kinematics(double* out) const {
  // highway-env KinematicObservation defaults: normalised by x +-5 max speed, y +-lane width *
  // lanes, v +-2 max speed; others relative to the ego; sorted by |dx|; see_behind = False.
  const Vehicle& e = v_[0];
  const double xs = 5 * k::kMaxSpeed, ys = cfg_.lane_width * cfg_.lanes_count, vs = 2 * k::kMaxSpeed;
  const double evx = e.speed * std::cos(e.heading), evy = e.speed * std::sin(e.heading);
  std::fill(out, out + 25, 0.0);
  out[0] = 1;
  out[1] = clampd(e.x / xs, -1, 1);
  out[2] = clampd(e.y / ys, -1, 1);
  out[3] = clampd(evx / vs, -1, 1);
  out[4] = clampd(evy / vs, -1, 1);
  // The 4 closest by |dx| among those within the perception distance and not far behind. The
  // x order lets us walk outwards from the ego.
  const int32_t n = static_cast<int32_t>(order_.size());
  int32_t lo = rank_[0] - 1, hi = rank_[0] + 1, count = 0;
  while (count < 4 && (lo >= 0 || hi < n)) {
    int32_t pick;
    const double dl = lo >= 0 ? e.x - v_[order_[lo]].x : std::numeric_limits<double>::infinity();
    const double dh = hi < n ? v_[order_[hi]].x - e.x : std::numeric_limits<double>::infinity();
    if (dh <= dl)
      pick = order_[hi++];
    else
      pick = order_[lo--];
    const Vehicle& c = v_[pick];
    const double dx = c.x - e.x, dy = c.y - e.y;
    if (std::min(dl, dh) > cfg_.perception_distance) break;
    if (!(dx > -2 * k::kLength) || std::sqrt(dx * dx + dy * dy) >= cfg_.perception_distance) continue;
    double* r = out + 5 * (count + 1);
    r[0] = 1;
    r[1] = clampd(dx / xs, -1, 1);
    r[2] = clampd(dy / ys, -1, 1);
    r[3] = clampd((c.speed * std::cos(c.heading) - evx) / vs, -1, 1);
    r[4] = clampd((c.speed * std::sin(c.heading) - evy) / vs, -1, 1);
    ++count;
  }
}

std::string Sim::default_predicates_json() const {
  // The paper's Table 8 for predicates.interval, in the table's order so the generated indices
  // are the paper's P_{0,0} .. P_{0,87}; two road-edge flags (P_{0,88}, P_{0,89}) and the side
  // cars' signs (P_{0,90} .. P_{0,93}) are appended.
  // Features are observation indices (see feature_names()).
  std::string s = "{\"predicates\": [\n";
  auto add = [&](const std::string& p) { s += "  " + p + ",\n"; };
  auto num = [](uint32_t i) { return std::to_string(i); };
  const uint32_t rows[4] = {obs::kAhead, obs::kBehind, obs::kLeft, obs::kRight};
  if (cfg_.observation == ObsKind::Relational) {
    add(R"({"name": "ego_exists", "flag": 0})");
    for (int r = 0; r < 4; ++r) add(std::string(R"({"name": ")") + kRel[r + 1] + R"(_exists", "flag": )" + num(rows[r]) + "}");
    const char* axes[4] = {"x", "y", "vx", "vy"};
    for (uint32_t a = 0; a < 4; ++a) {
      const char* edges = a < 2 ? R"([0, 1, 2.5, 5, 10, "inf"])" : R"([0, 0.5, 1, 3, 6, "inf"])";
      for (int r = 0; r < 4; ++r)
        add(std::string(R"({"name": "d)") + axes[a] + "_" + kRel[r + 1] + R"(", "transform": "x-y", "features": [)" +
            num(1 + a) + ", " + num(rows[r] + 1 + a) + R"(], "abs": true, "edges": )" + edges + "}");
    }
  } else {
    for (int r = 0; r < 4; ++r) add(std::string(R"({"name": ")") + kKin[r + 1] + R"(_exists", "flag": )" + num(5 * (r + 1)) + "}");
  }
  add(R"({"name": "lane_vs_target", "transform": "x-y", "features": [)" + num(obs::kL0) + ", " + num(obs::kL1) +
      R"(], "edges": ["-inf", -0.1, 0.1, "inf"]})");
  add(R"({"name": "left_lane_exists", "flag": )" + num(obs::kLeftLane) + "}");
  add(R"({"name": "right_lane_exists", "flag": )" + num(obs::kRightLane) + "}");
  if (cfg_.observation == ObsKind::Relational) {
    // Signs the |dx| / |dvx| predicates drop for the side lanes (P90-P93): whether that car is
    // ahead and whether it is faster. A merge is safe next to a car ahead that is faster, not
    // next to one closing from behind; |.| alone cannot tell the two apart.
    for (int r = 2; r < 4; ++r) {
      const std::string row = kRel[r + 1];
      add(R"({"name": ")" + row + R"(_ahead", "transform": "x", "features": [)" + num(rows[r] + 1) + R"(], "edges": [0, "inf"]})");
      add(R"({"name": ")" + row + R"(_faster", "transform": "x-y", "features": [)" + num(rows[r] + 3) + ", 3" +
          R"(], "edges": [0, "inf"]})");
    }
  }
  s.erase(s.size() - 2);  // the last ",\n"
  s += "\n]}\n";
  return s;
}

}  // namespace highway
