// The Physics interface on Bullet (single precision, sequential-impulse solver).
#include <btBulletDynamicsCommon.h>

#include <stdexcept>
#include <vector>

#include "hilorl_fetch/physics.hpp"

namespace hilorl::fetch {
namespace {

btVector3 bt(const Vec3& v) { return btVector3(btScalar(v.x), btScalar(v.y), btScalar(v.z)); }

class BulletPhysics final : public Physics {
 public:
  BulletPhysics() : config_(std::make_unique<btDefaultCollisionConfiguration>()) {}
  ~BulletPhysics() override { destroy(); }
  const char* engine() const override { return "bullet"; }

  void clear(const WorldParams& p) override {
    destroy();
    // A fresh dispatcher, broadphase and solver each time: no pair-cache order or warm-start
    // impulse survives a reset, so a rebuilt scene replays bit for bit.
    dispatcher_ = std::make_unique<btCollisionDispatcher>(config_.get());
    broadphase_ = std::make_unique<btDbvtBroadphase>();
    solver_ = std::make_unique<btSequentialImpulseConstraintSolver>();
    world_ = std::make_unique<btDiscreteDynamicsWorld>(dispatcher_.get(), broadphase_.get(), solver_.get(),
                                                        config_.get());
    world_->setGravity(btVector3(0, 0, btScalar(p.gravity)));
    world_->setForceUpdateAllAabbs(false);  // the table never moves
    btContactSolverInfo& info = world_->getSolverInfo();
    info.m_numIterations = static_cast<int>(p.solver_iterations);
    info.m_erp = btScalar(p.contact_erp);
    info.m_erp2 = btScalar(p.contact_erp);
    contacts_ = 0;
  }

  int add_box(const BoxDesc& d) override {
    auto shape = std::make_unique<btBoxShape>(bt(d.half));
    shape->setMargin(btScalar(0.0005));
    btVector3 inertia(0, 0, 0);
    if (d.mass > 0) shape->calculateLocalInertia(btScalar(d.mass), inertia);
    btRigidBody::btRigidBodyConstructionInfo ci(btScalar(d.mass), nullptr, shape.get(), inertia);
    ci.m_startWorldTransform.setOrigin(bt(d.pos));
    ci.m_startWorldTransform.setRotation(
        btQuaternion(btScalar(d.rot.x), btScalar(d.rot.y), btScalar(d.rot.z), btScalar(d.rot.w)));
    ci.m_friction = btScalar(d.friction);
    ci.m_restitution = 0;
    auto body = std::make_unique<btRigidBody>(ci);
    body->setActivationState(DISABLE_DEACTIVATION);
    body->setFlags(0);  // no gyroscopic term: slow boxes, and ODE does the same below
    if (d.lock_rotation) body->setAngularFactor(btVector3(0, 0, 0));
    const int id = static_cast<int>(bodies_.size());
    if (id >= 8) throw std::runtime_error("bullet backend: at most 8 bodies");
    body->setUserIndex(id);
    world_->addRigidBody(body.get());
    shapes_.push_back(std::move(shape));
    bodies_.push_back(std::move(body));
    return id;
  }

  int add_slider(const SliderDesc& s) override {
    btRigidBody& a = *bodies_.at(s.parent);
    btRigidBody& b = *bodies_.at(s.child);
    // Frames whose x axis is the slide axis: frame A at the child's build position in the
    // parent, frame B at the child's origin.
    btVector3 x = bt(s.axis).normalized(), y, z;
    btPlaneSpace1(x, y, z);
    btMatrix3x3 basis_world(x.x(), y.x(), z.x(), x.y(), y.y(), z.y(), x.z(), y.z(), z.z());
    const btTransform& ta = a.getWorldTransform();
    const btTransform& tb = b.getWorldTransform();
    btTransform fa(ta.getBasis().transpose() * basis_world, ta.invXform(tb.getOrigin()));
    btTransform fb(tb.getBasis().transpose() * basis_world, btVector3(0, 0, 0));
    auto c = std::make_unique<btSliderConstraint>(a, b, fa, fb, true);
    c->setLowerLinLimit(btScalar(s.lower));
    c->setUpperLinLimit(btScalar(s.upper));
    c->setLowerAngLimit(0);
    c->setUpperAngLimit(0);
    // No bounce at the travel limits (Bullet's default limit restitution is 0.7).
    c->setRestitutionLimLin(0);
    c->setDampingLimLin(1);
    c->setSoftnessLimLin(1);
    c->setPoweredLinMotor(true);
    c->setMaxLinMotorForce(0);
    world_->addConstraint(c.get(), true);  // no collisions between the jointed bodies
    Slider sl;
    sl.parent = s.parent, sl.child = s.child;
    sl.axis_local = ta.getBasis().transpose() * x;
    sl.offset = fa.getOrigin().dot(sl.axis_local);
    sl.c = std::move(c);
    sliders_.push_back(std::move(sl));
    return static_cast<int>(sliders_.size() - 1);
  }

  void set_slider_motor(int j, double velocity, double max_force) override {
    btSliderConstraint& c = *sliders_[j].c;
    c.setTargetLinMotorVelocity(btScalar(velocity));
    c.setMaxLinMotorForce(btScalar(max_force));
  }

  double slider_position(int j) const override {
    const Slider& s = sliders_[j];
    const btTransform& ta = bodies_[s.parent]->getWorldTransform();
    btVector3 rel = ta.invXform(bodies_[s.child]->getWorldTransform().getOrigin());
    return double(rel.dot(s.axis_local)) - double(s.offset);
  }

  void apply_force(int b, const Vec3& f) override { bodies_[b]->applyCentralForce(bt(f)); }

  void step(double dt) override {
    world_->stepSimulation(btScalar(dt), 0);  // maxSubSteps = 0: exactly one step of dt
    // Contacts of this step: manifolds with a point at (or inside) contact distance.
    contacts_ = 0;
    const int n = dispatcher_->getNumManifolds();
    for (int i = 0; i < n; ++i) {
      const btPersistentManifold* m = dispatcher_->getManifoldByIndexInternal(i);
      bool touching = false;
      for (int k = 0; k < m->getNumContacts() && !touching; ++k)
        touching = m->getContactPoint(k).getDistance() < btScalar(0.001);
      if (!touching) continue;
      const int a = m->getBody0()->getUserIndex(), b = m->getBody1()->getUserIndex();
      contacts_ |= bit(a, b) | bit(b, a);
    }
  }

  BodyState body(int b) const override {
    const btRigidBody& r = *bodies_[b];
    const btTransform& t = r.getWorldTransform();
    const btQuaternion q = t.getRotation();
    BodyState s;
    s.pos = {t.getOrigin().x(), t.getOrigin().y(), t.getOrigin().z()};
    s.rot = {q.w(), q.x(), q.y(), q.z()};
    s.linvel = {r.getLinearVelocity().x(), r.getLinearVelocity().y(), r.getLinearVelocity().z()};
    s.angvel = {r.getAngularVelocity().x(), r.getAngularVelocity().y(), r.getAngularVelocity().z()};
    return s;
  }

  bool in_contact(int a, int b) const override { return (contacts_ & bit(a, b)) != 0; }

 private:
  struct Slider {
    int parent = 0, child = 0;
    btVector3 axis_local;
    btScalar offset = 0;
    std::unique_ptr<btSliderConstraint> c;
  };
  static uint64_t bit(int a, int b) { return uint64_t(1) << (a * 8 + b); }

  void destroy() {
    if (world_) {
      for (auto& s : sliders_) world_->removeConstraint(s.c.get());
      for (auto& b : bodies_) world_->removeRigidBody(b.get());
    }
    sliders_.clear();
    bodies_.clear();
    shapes_.clear();
    world_.reset();
    solver_.reset();
    broadphase_.reset();
    dispatcher_.reset();
  }

  std::unique_ptr<btDefaultCollisionConfiguration> config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver_;
  std::unique_ptr<btDiscreteDynamicsWorld> world_;
  std::vector<std::unique_ptr<btBoxShape>> shapes_;
  std::vector<std::unique_ptr<btRigidBody>> bodies_;
  std::vector<Slider> sliders_;
  uint64_t contacts_ = 0;
};

}  // namespace

std::unique_ptr<Physics> make_bullet_physics() { return std::make_unique<BulletPhysics>(); }

}  // namespace hilorl::fetch
