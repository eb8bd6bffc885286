// Collisions between cars: a cheap culling stage (our lane-sorted sweep, FCL's dynamic AABB tree
// broadphase, or all pairs), highway-env's swept separating-axis test for "will intersect" with
// the push-apart translation, and FCL's box-box narrowphase for "intersecting now".
#pragma once
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "vehicle.hpp"

namespace highway {

enum class Culling : uint32_t { Sweep = 0, FclBroadphase = 1, AllPairs = 2 };

struct Rect {
  double x, y, heading, length, width;
};

struct SatResult {
  bool intersecting = false;
  bool will_intersect = false;
  double tx = 0, ty = 0;  // translation that separates a from b (valid when will_intersect)
};

// highway-env's are_polygons_intersecting on two rectangles: a moves by (dax, day), b by
// (dbx, dby). Touching rectangles count as intersecting (interval distance 0 is not > 0).
// `numpy_order`: highway-env's exact arithmetic (corners and centres in numpy's order of
// operations, its interval distance) for compat "highway-env".
SatResult sat_test(const Rect& a, const Rect& b, double dax, double day, double dbx, double dby,
                   bool numpy_order = false);

// FCL box-box narrowphase (boxes of height 1.5 m on the ground plane).
class FclNarrowphase {
 public:
  FclNarrowphase();
  ~FclNarrowphase();
  bool intersecting(const Rect& a, const Rect& b) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Candidate pairs for one frame. Every variant is conservative (never drops a pair that the
// swept test would report), so the exact results do not depend on the variant.
class Culler {
 public:
  explicit Culler(Culling kind);
  ~Culler();
  Culling kind() const { return kind_; }
  // Pairs (i < j) sorted by (i, j); `order` is the vehicles sorted by x; only pairs where at
  // least one car has check_collisions are kept.
  void candidates(const std::vector<Vehicle>& v, const std::vector<int32_t>& order, double dt,
                  std::vector<std::pair<int32_t, int32_t>>& out);

 private:
  Culling kind_;
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

inline Rect rect_of(const Vehicle& v) { return Rect{v.x, v.y, v.heading, k::kLength, k::kWidth}; }

}  // namespace highway
