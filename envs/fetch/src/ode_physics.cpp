// The Physics interface on ODE (double precision, QuickStep solver).
#include <ode/ode.h>

#include <mutex>
#include <stdexcept>
#include <vector>

#include "hilorl_fetch/physics.hpp"

namespace hilorl::fetch {
namespace {

// ODE's library initialisation is reference-counted but not thread-safe: guard it here.
std::mutex g_ode_mutex;
int g_ode_users = 0;

class OdePhysics final : public Physics {
 public:
  OdePhysics() {
    std::lock_guard<std::mutex> lock(g_ode_mutex);
    if (g_ode_users++ == 0) dInitODE2(0);
  }
  ~OdePhysics() override {
    destroy();
    std::lock_guard<std::mutex> lock(g_ode_mutex);
    if (--g_ode_users == 0) dCloseODE();
  }
  const char* engine() const override { return "ode"; }

  void clear(const WorldParams& p) override {
    destroy();
    dAllocateODEDataForThread(dAllocateMaskAll);
    world_ = dWorldCreate();
    // Each world steps with its own threading implementation: ODE's default one is a shared
    // object, and two worlds stepping on two threads corrupt its job list.
    threading_ = dThreadingAllocateSelfThreadedImplementation();
    dWorldSetStepThreadingImplementation(world_, dThreadingImplementationGetFunctions(threading_), threading_);
    space_ = dSimpleSpaceCreate(nullptr);  // five geoms: a simple space beats a hash space
    group_ = dJointGroupCreate(0);
    dWorldSetGravity(world_, 0, 0, p.gravity);
    dWorldSetQuickStepNumIterations(world_, static_cast<int>(p.solver_iterations));
    dWorldSetERP(world_, 0.2);
    dWorldSetCFM(world_, 1e-9);
    // A thin surface layer and a capped correcting velocity keep squeezed grasps from jittering.
    dWorldSetContactSurfaceLayer(world_, 0.0005);
    dWorldSetContactMaxCorrectingVel(world_, 0.5);
    dWorldSetAutoDisableFlag(world_, 0);
    erp_ = p.contact_erp;
    cfm_ = p.contact_cfm;
    contacts_ = 0;
  }

  int add_box(const BoxDesc& d) override {
    const int id = static_cast<int>(boxes_.size());
    if (id >= 8) throw std::runtime_error("ode backend: at most 8 bodies");
    Box b;
    b.geom = dCreateBox(space_, 2 * d.half.x, 2 * d.half.y, 2 * d.half.z);  // full side lengths
    b.friction = d.friction;
    dGeomSetData(b.geom, reinterpret_cast<void*>(static_cast<intptr_t>(id)));
    dQuaternion q = {d.rot.w, d.rot.x, d.rot.y, d.rot.z};
    if (d.mass > 0) {
      b.body = dBodyCreate(world_);
      dMass m;
      dMassSetBoxTotal(&m, d.mass, 2 * d.half.x, 2 * d.half.y, 2 * d.half.z);
      dBodySetMass(b.body, &m);
      dBodySetAutoDisableFlag(b.body, 0);
      dBodySetGyroscopicMode(b.body, 0);
      dGeomSetBody(b.geom, b.body);
      dBodySetPosition(b.body, d.pos.x, d.pos.y, d.pos.z);
      dBodySetQuaternion(b.body, q);
      if (d.lock_rotation) {
        // An angular motor against the world holds the orientation inside the solver; the zero
        // angular-speed cap removes what the iterations leave.
        dJointID am = dJointCreateAMotor(world_, nullptr);
        dJointAttach(am, b.body, nullptr);
        dJointSetAMotorMode(am, dAMotorUser);
        dJointSetAMotorNumAxes(am, 3);
        dJointSetAMotorAxis(am, 0, 0, 1, 0, 0);
        dJointSetAMotorAxis(am, 1, 0, 0, 1, 0);
        dJointSetAMotorAxis(am, 2, 0, 0, 0, 1);
        for (int param : {dParamVel, dParamVel2, dParamVel3}) dJointSetAMotorParam(am, param, 0);
        for (int param : {dParamFMax, dParamFMax2, dParamFMax3}) dJointSetAMotorParam(am, param, 1e4);
        dBodySetMaxAngularSpeed(b.body, 0);
      }
    } else {
      dGeomSetPosition(b.geom, d.pos.x, d.pos.y, d.pos.z);
      dGeomSetQuaternion(b.geom, q);
    }
    boxes_.push_back(b);
    return id;
  }

  int add_slider(const SliderDesc& s) override {
    dJointID j = dJointCreateSlider(world_, nullptr);
    // body1 = child: the position grows as the child moves along +axis relative to the parent.
    dJointAttach(j, boxes_.at(s.child).body, boxes_.at(s.parent).body);
    dJointSetSliderAxis(j, s.axis.x, s.axis.y, s.axis.z);
    dJointSetSliderParam(j, dParamLoStop, s.lower);
    dJointSetSliderParam(j, dParamHiStop, s.upper);
    dJointSetSliderParam(j, dParamFMax, 0);
    sliders_.push_back(j);
    return static_cast<int>(sliders_.size() - 1);
  }

  void set_slider_motor(int j, double velocity, double max_force) override {
    dJointSetSliderParam(sliders_[j], dParamVel, velocity);
    dJointSetSliderParam(sliders_[j], dParamFMax, max_force);
  }

  double slider_position(int j) const override { return dJointGetSliderPosition(sliders_[j]); }

  void apply_force(int b, const Vec3& f) override { dBodyAddForce(boxes_[b].body, f.x, f.y, f.z); }

  void step(double dt) override {
    contacts_ = 0;
    // No global state is touched per step (ODE 0.16's QuickStep results do not depend on the
    // global dRand seed; checked), so instances on different threads stay independent.
    dSpaceCollide(space_, this, &OdePhysics::near_callback);
    dWorldQuickStep(world_, dt);
    dJointGroupEmpty(group_);
  }

  BodyState body(int b) const override {
    BodyState s;
    const Box& x = boxes_[b];
    if (!x.body) {
      const dReal* p = dGeomGetPosition(x.geom);
      dQuaternion q;
      dGeomGetQuaternion(x.geom, q);
      s.pos = {p[0], p[1], p[2]};
      s.rot = {q[0], q[1], q[2], q[3]};
      return s;
    }
    const dReal* p = dBodyGetPosition(x.body);
    const dReal* q = dBodyGetQuaternion(x.body);
    const dReal* v = dBodyGetLinearVel(x.body);
    const dReal* w = dBodyGetAngularVel(x.body);
    s.pos = {p[0], p[1], p[2]};
    s.rot = {q[0], q[1], q[2], q[3]};
    s.linvel = {v[0], v[1], v[2]};
    s.angvel = {w[0], w[1], w[2]};
    return s;
  }

  bool in_contact(int a, int b) const override { return (contacts_ & bit(a, b)) != 0; }

 private:
  struct Box {
    dGeomID geom = nullptr;
    dBodyID body = nullptr;
    double friction = 1;
  };
  static uint64_t bit(int a, int b) { return uint64_t(1) << (a * 8 + b); }

  static void near_callback(void* data, dGeomID g1, dGeomID g2) {
    auto* self = static_cast<OdePhysics*>(data);
    dBodyID b1 = dGeomGetBody(g1), b2 = dGeomGetBody(g2);
    if (!b1 && !b2) return;
    if (b1 && b2 && dAreConnectedExcluding(b1, b2, dJointTypeContact)) return;
    constexpr int kMax = 4;  // box-box gives up to 8; 4 hold a face and halve the solver rows
    dContact c[kMax];
    const int n = dCollide(g1, g2, kMax, &c[0].geom, sizeof(dContact));
    if (n <= 0) return;
    const int i1 = static_cast<int>(reinterpret_cast<intptr_t>(dGeomGetData(g1)));
    const int i2 = static_cast<int>(reinterpret_cast<intptr_t>(dGeomGetData(g2)));
    self->contacts_ |= bit(i1, i2) | bit(i2, i1);
    // Approx1: mu is a Coulomb coefficient (the product of the two surfaces', as in Bullet).
    const double mu = self->boxes_[i1].friction * self->boxes_[i2].friction;
    for (int k = 0; k < n; ++k) {
      c[k].surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
      c[k].surface.mu = mu;
      c[k].surface.soft_erp = self->erp_;
      c[k].surface.soft_cfm = self->cfm_;
      dJointID j = dJointCreateContact(self->world_, self->group_, &c[k]);
      dJointAttach(j, b1, b2);
    }
  }

  void destroy() {
    if (group_) dJointGroupDestroy(group_);
    if (space_) dSpaceDestroy(space_);  // destroys its geoms (cleanup mode on by default)
    if (world_) {
      dWorldSetStepThreadingImplementation(world_, nullptr, nullptr);
      dWorldDestroy(world_);  // destroys bodies and joints
    }
    if (threading_) dThreadingFreeImplementation(threading_);
    group_ = nullptr, space_ = nullptr, world_ = nullptr, threading_ = nullptr;
    boxes_.clear();
    sliders_.clear();
  }

  dWorldID world_ = nullptr;
  dThreadingImplementationID threading_ = nullptr;
  dSpaceID space_ = nullptr;
  dJointGroupID group_ = nullptr;
  std::vector<Box> boxes_;
  std::vector<dJointID> sliders_;
  double erp_ = 0.2, cfm_ = 1e-5;
  uint64_t contacts_ = 0;
};

}  // namespace

std::unique_ptr<Physics> make_ode_physics() { return std::make_unique<OdePhysics>(); }

}  // namespace hilorl::fetch
