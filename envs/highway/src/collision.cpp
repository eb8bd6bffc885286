#include "collision.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

namespace highway {

namespace {

struct Poly {
  double px[5], py[5];  // closed: the first corner repeated
};

Poly polygon(const Rect& r, bool numpy_order) {
  const double hl = r.length / 2, hw = r.width / 2;
  const double c = std::cos(r.heading), s = std::sin(r.heading);
  const double lx[4] = {-hl, -hl, hl, hl}, ly[4] = {-hw, hw, hw, -hw};
  Poly p;
  for (int i = 0; i < 4; ++i) {
    if (numpy_order) {  // (rotation @ corners) + position
      p.px[i] = (c * lx[i] - s * ly[i]) + r.x;
      p.py[i] = (s * lx[i] + c * ly[i]) + r.y;
    } else {
      p.px[i] = r.x + c * lx[i] - s * ly[i];
      p.py[i] = r.y + s * lx[i] + c * ly[i];
    }
  }
  p.px[4] = p.px[0];
  p.py[4] = p.py[0];
  return p;
}

void project(const Poly& p, double nx, double ny, double& lo, double& hi) {
  lo = std::numeric_limits<double>::infinity();
  hi = -lo;
  for (int i = 0; i < 4; ++i) {
    const double d = p.px[i] * nx + p.py[i] * ny;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
}

double interval_distance(double min_a, double max_a, double min_b, double max_b, bool numpy_order) {
  // highway-env's: negative when the intervals overlap. Ours picks the other branch when a starts
  // inside b, which only changes the overlap depth (and so the push-apart vector).
  if (numpy_order) return min_a < min_b ? min_b - max_a : min_a - max_b;
  return min_a < max_b ? min_b - max_a : min_a - max_b;
}

}  // namespace

SatResult sat_test(const Rect& ra, const Rect& rb, double dax, double day, double dbx, double dby,
                   bool numpy_order) {
  const Poly a = polygon(ra, numpy_order), b = polygon(rb, numpy_order);
  SatResult out;
  bool intersecting = true, will_intersect = true;
  double min_distance = std::numeric_limits<double>::infinity();
  double axis_x = 0, axis_y = 0;
  // Centres as highway-env computes them (mean of the four corners).
  double cax = 0, cay = 0, cbx = 0, cby = 0;
  for (int i = 0; i < 4; ++i) cax += a.px[i], cay += a.py[i], cbx += b.px[i], cby += b.py[i];
  const double ddx = numpy_order ? cax / 4 - cbx / 4 : (cax - cbx) / 4;
  const double ddy = numpy_order ? cay / 4 - cby / 4 : (cay - cby) / 4;
  const Poly* polys[2] = {&a, &b};
  for (const Poly* pg : polys) {
    for (int e = 0; e < 4 && (intersecting || will_intersect); ++e) {
      double nx = -pg->py[e + 1] + pg->py[e], ny = pg->px[e + 1] - pg->px[e];
      const double n = std::sqrt(nx * nx + ny * ny);
      nx /= n, ny /= n;
      double min_a, max_a, min_b, max_b;
      project(a, nx, ny, min_a, max_a);
      project(b, nx, ny, min_b, max_b);
      if (interval_distance(min_a, max_a, min_b, max_b, numpy_order) > 0) intersecting = false;
      const double vp = nx * (dax - dbx) + ny * (day - dby);
      if (vp < 0)
        min_a += vp;
      else
        max_a += vp;
      const double dist = interval_distance(min_a, max_a, min_b, max_b, numpy_order);
      if (dist > 0) will_intersect = false;
      if (!intersecting && !will_intersect) break;
      if (std::abs(dist) < min_distance) {
        min_distance = std::abs(dist);
        const bool same = ddx * nx + ddy * ny > 0;
        axis_x = same ? nx : -nx;
        axis_y = same ? ny : -ny;
      }
    }
  }
  out.intersecting = intersecting;
  out.will_intersect = will_intersect;
  if (will_intersect) out.tx = min_distance * axis_x, out.ty = min_distance * axis_y;
  return out;
}

// ------------------------------------------------------------------ FCL narrowphase

struct FclNarrowphase::Impl {
  std::shared_ptr<fcl::Boxd> box_a, box_b;
  mutable fcl::CollisionObjectd a, b;
  Impl()
      : box_a(std::make_shared<fcl::Boxd>(k::kLength, k::kWidth, 1.5)),
        box_b(std::make_shared<fcl::Boxd>(k::kLength, k::kWidth, 1.5)),
        a(box_a),
        b(box_b) {}
};

FclNarrowphase::FclNarrowphase() : impl_(std::make_unique<Impl>()) {}
FclNarrowphase::~FclNarrowphase() = default;

static fcl::Transform3d pose_of(const Rect& r) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.linear() = fcl::AngleAxisd(r.heading, fcl::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = fcl::Vector3d(r.x, r.y, 0.75);
  return t;
}

bool FclNarrowphase::intersecting(const Rect& ra, const Rect& rb) const {
  if (ra.length != impl_->box_a->side[0] || ra.width != impl_->box_a->side[1])
    impl_->box_a->side = fcl::Vector3d(ra.length, ra.width, 1.5);
  if (rb.length != impl_->box_b->side[0] || rb.width != impl_->box_b->side[1])
    impl_->box_b->side = fcl::Vector3d(rb.length, rb.width, 1.5);
  impl_->a.setTransform(pose_of(ra));
  impl_->b.setTransform(pose_of(rb));
  fcl::CollisionRequestd request;  // one contact, no penetration depth: a yes / no answer
  fcl::CollisionResultd result;
  fcl::collide(&impl_->a, &impl_->b, request, result);
  return result.isCollision();
}

// ------------------------------------------------------------------ culling

namespace {

// A collision object whose AABB we set ourselves: the car's AABB grown by the distance it can
// travel this frame (FCL would otherwise recompute it from the geometry).
class CullObject : public fcl::CollisionObjectd {
 public:
  explicit CullObject(const std::shared_ptr<fcl::CollisionGeometryd>& g) : fcl::CollisionObjectd(g) {}
  void set_aabb(double x0, double y0, double x1, double y1) {
    aabb.min_ = fcl::Vector3d(x0, y0, 0.0);
    aabb.max_ = fcl::Vector3d(x1, y1, 1.5);
  }
};

inline double reach(const Vehicle& a, const Vehicle& b, double dt) {
  // Half the sum of the diagonals plus both displacements: beyond this the swept test is false.
  static const double diag = std::sqrt(k::kLength * k::kLength + k::kWidth * k::kWidth);
  return diag + (std::abs(a.speed) + std::abs(b.speed)) * dt;
}

inline bool near(const Vehicle& a, const Vehicle& b, double dt) {
  const double dx = a.x - b.x, dy = a.y - b.y, r = reach(a, b, dt);
  return dx * dx + dy * dy <= r * r;
}

inline void push_pair(std::vector<std::pair<int32_t, int32_t>>& out, int32_t i, int32_t j) {
  out.emplace_back(std::min(i, j), std::max(i, j));
}

}  // namespace

struct Culler::Tree {
  fcl::DynamicAABBTreeCollisionManagerd manager;
  std::shared_ptr<fcl::Boxd> geometry = std::make_shared<fcl::Boxd>(k::kLength, k::kWidth, 1.5);
  std::vector<std::unique_ptr<CullObject>> objects;
  std::vector<std::pair<int32_t, int32_t>>* out = nullptr;
  const std::vector<Vehicle>* vehicles = nullptr;
  double dt = 0;
};

Culler::Culler(Culling kind) : kind_(kind) {
  if (kind_ == Culling::FclBroadphase) tree_ = std::make_unique<Tree>();
}
Culler::~Culler() = default;

void Culler::candidates(const std::vector<Vehicle>& v, const std::vector<int32_t>& order, double dt,
                        std::vector<std::pair<int32_t, int32_t>>& out) {
  out.clear();
  const int32_t n = static_cast<int32_t>(v.size());
  if (kind_ == Culling::AllPairs) {
    for (int32_t i = 0; i < n; ++i)
      for (int32_t j = i + 1; j < n; ++j)
        if ((v[i].check_collisions || v[j].check_collisions) && near(v[i], v[j], dt)) out.emplace_back(i, j);
    return;  // already in (i, j) order
  }
  if (kind_ == Culling::Sweep) {
    // Cars sorted by x: stop scanning at the first car beyond the largest possible reach.
    double vmax = 0;
    for (const auto& c : v) vmax = std::max(vmax, std::abs(c.speed));
    const double diag = std::sqrt(k::kLength * k::kLength + k::kWidth * k::kWidth);
    const double max_reach = diag + 2 * vmax * dt;
    for (int32_t r = 0; r < n; ++r) {
      const Vehicle& a = v[order[r]];
      for (int32_t s = r + 1; s < n; ++s) {
        const Vehicle& b = v[order[s]];
        if (b.x - a.x > max_reach) break;
        if ((a.check_collisions || b.check_collisions) && near(a, b, dt)) push_pair(out, order[r], order[s]);
      }
    }
  } else {
    Tree& t = *tree_;
    if (t.objects.size() != v.size()) {
      t.manager.clear();
      t.objects.clear();
      for (int32_t i = 0; i < n; ++i) {
        t.objects.push_back(std::make_unique<CullObject>(t.geometry));
        t.objects.back()->setUserData(reinterpret_cast<void*>(static_cast<intptr_t>(i)));
      }
      std::vector<fcl::CollisionObjectd*> raw;
      for (auto& o : t.objects) raw.push_back(o.get());
      for (int32_t i = 0; i < n; ++i) {
        const Vehicle& c = v[i];
        t.objects[i]->set_aabb(c.x - 3, c.y - 3, c.x + 3, c.y + 3);
      }
      t.manager.registerObjects(raw);
      t.manager.setup();
    }
    for (int32_t i = 0; i < n; ++i) {
      const Vehicle& c = v[i];
      // Half extents of the rotated rectangle's AABB, grown by this frame's travel.
      const double ch = std::abs(std::cos(c.heading)), sh = std::abs(std::sin(c.heading));
      const double grow = std::abs(c.speed) * dt + 1e-9;
      const double ex = 0.5 * (k::kLength * ch + k::kWidth * sh) + grow;
      const double ey = 0.5 * (k::kLength * sh + k::kWidth * ch) + grow;
      t.objects[i]->set_aabb(c.x - ex, c.y - ey, c.x + ex, c.y + ey);
    }
    t.manager.update();
    t.out = &out;
    t.vehicles = &v;
    t.dt = dt;
    t.manager.collide(&t, [](fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data) {
      auto* tr = static_cast<Tree*>(data);
      const auto i = static_cast<int32_t>(reinterpret_cast<intptr_t>(o1->getUserData()));
      const auto j = static_cast<int32_t>(reinterpret_cast<intptr_t>(o2->getUserData()));
      const auto& vv = *tr->vehicles;
      if ((vv[i].check_collisions || vv[j].check_collisions) && near(vv[i], vv[j], tr->dt))
        push_pair(*tr->out, i, j);
      return false;  // keep going: we want every pair
    });
  }
  // The sweep and the tree report pairs in their own order; act on them in id order.
  std::sort(out.begin(), out.end());
}

}  // namespace highway
