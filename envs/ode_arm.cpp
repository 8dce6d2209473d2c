#include "envs/ode_arm.hpp"

#include <atomic>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <mutex>

#include <Eigen/Eigenvalues>
#include <ode/ode.h>

#include "core/error.hpp"

namespace isc3 {
namespace {

std::atomic<int> g_message_count{0};
std::mutex g_message_mutex;
std::string g_last_message;

std::string format_message(const char* kind, int num, const char* msg, va_list ap) {
  char buffer[1024];
  std::vsnprintf(buffer, sizeof buffer, msg, ap);
  return std::string("ODE ") + kind + " " + std::to_string(num) + ": " + buffer;
}

// ODE calls exit()/abort() after an error or debug handler returns, so these must not return: they
// throw, and the exception unwinds through ODE's C++ frames to our caller.
[[noreturn]] void ode_error_handler(int num, const char* msg, va_list ap) { throw Error(format_message("error", num, msg, ap)); }
[[noreturn]] void ode_debug_handler(int num, const char* msg, va_list ap) { throw Error(format_message("internal error", num, msg, ap)); }
void ode_message_handler(int num, const char* msg, va_list ap) {
  std::string text = format_message("message", num, msg, ap);
  std::lock_guard<std::mutex> lock(g_message_mutex);
  g_last_message = std::move(text);
  ++g_message_count;
}

void init_ode_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    dSetErrorHandler(ode_error_handler);
    dSetDebugHandler(ode_debug_handler);
    dSetMessageHandler(ode_message_handler);
    if (!dInitODE2(0)) throw Error("OdeArm: dInitODE2 failed");
  });
  // Each thread that uses ODE's collision needs its own data.
  thread_local bool thread_ready = false;
  if (!thread_ready) {
    dAllocateODEDataForThread(dAllocateMaskAll);
    thread_ready = true;
  }
}

void to_ode(const Eigen::Matrix3d& r, dMatrix3 out) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out[4 * i + j] = r(i, j);
    out[4 * i + 3] = 0;
  }
}

Eigen::Matrix3d from_ode(const dReal* r) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r[4 * i + j];
  return m;
}

}  // namespace

struct OdeArm::Impl {
  const ArmKinematics* kin = nullptr;
  OdeArmOptions options;
  dWorldID world = nullptr;
  dSpaceID arm_space = nullptr;
  dGeomID table = nullptr;
  dJointGroupID contacts = nullptr;
  std::vector<dBodyID> bodies;
  std::vector<dJointID> joints;
  std::vector<bool> revolute;
  Eigen::VectorXd q_zero;  // joint positions at which the ODE joints read 0 (the middle of each range)
  int num_geoms = 0;
  int contacts_last_step = 0;
  // Each world gets its own (single-threaded) stepping implementation: ODE's default one is shared
  // by all worlds of the process and breaks when worlds step on several threads (vector envs).
  dThreadingImplementationID threading = nullptr;
  // Each body's pose and angular velocity where ODE keeps them (dBodyGetPosition, ...: pointers into the
  // body, fixed while it exists), read every step without a call per value.
  struct BodyState {
    const dReal* pos = nullptr;   // centre of mass
    const dReal* rot = nullptr;   // 3x4, row major
    const dReal* quat = nullptr;  // w, x, y, z
    const dReal* omega = nullptr;
  };
  std::vector<BodyState> state;
  // Per hinge: the axis in the child body's frame, the last reading (the angle and its half-angle pair
  // (w, s), unnormalised, whose atan2(s, w) is -angle / 2), and the rows that give (w, s) from the
  // relative rotation p = conj(q_child) q_parent: w = wrow . p, s = srow . p (p times the inverse of
  // its value at creation, then the scalar part and the vector part along the axis).
  struct Hinge {
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    Eigen::Vector4d wrow = Eigen::Vector4d::UnitX(), srow = Eigen::Vector4d::Zero();
    double w = 1, s = 0, angle = 0;
  };
  std::vector<Hinge> hinges;

  // p = conj(q_child) q_parent of hinge i (q_parent = 1 for the first), as (w, x, y, z).
  Eigen::Vector4d relative_rotation(int i) const {
    const dReal* a = state[i].quat;
    if (i == 0) return Eigen::Vector4d(a[0], -a[1], -a[2], -a[3]);
    const dReal* b = state[i - 1].quat;
    return Eigen::Vector4d(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3],
                           a[0] * b[1] - b[0] * a[1] - (a[2] * b[3] - a[3] * b[2]),
                           a[0] * b[2] - b[0] * a[2] - (a[3] * b[1] - a[1] * b[3]),
                           a[0] * b[3] - b[0] * a[3] - (a[1] * b[2] - a[2] * b[1]));
  }
  // Hinge angles from scratch (after the bodies were placed). ODE's dJointGetHingeAngle takes the
  // vector part's norm with the axis's sign instead of its part along the axis, which differs by the
  // joint's off-axis constraint error; the part along the axis does not see that error to first order.
  void anchor_hinges() {
    for (size_t i = 0; i < hinges.size(); ++i) {
      if (!revolute[i]) continue;
      Hinge& h = hinges[i];
      const Eigen::Vector4d p = relative_rotation(static_cast<int>(i));
      h.w = h.wrow.dot(p), h.s = h.srow.dot(p);
      h.angle = -2 * std::atan2(h.s, h.w);
      if (h.angle > M_PI) h.angle -= 2 * M_PI;
      if (h.angle <= -M_PI) h.angle += 2 * M_PI;
    }
  }
  // Hinge angles from the last reading: the half-angle turned since then is atan2 of the cross and dot
  // products of the new and the last pair, which within a few steps is a small angle t whose atan is
  // t (1 - t^2/3 + t^4/5 - t^6/7) to the last bit for |t| <= 1e-3 (the first term left out is t^9 / 9).
  void advance_hinges() {
    for (size_t i = 0; i < hinges.size(); ++i) {
      if (!revolute[i]) continue;
      Hinge& h = hinges[i];
      const Eigen::Vector4d p = relative_rotation(static_cast<int>(i));
      const double w = h.wrow.dot(p), s = h.srow.dot(p);
      const double y = s * h.w - w * h.s, x = w * h.w + s * h.s;
      double turned;
      if (x > 0 && std::abs(y) <= 1e-3 * x) {
        const double t = y / x, t2 = t * t;
        turned = t * (1 - t2 * (1.0 / 3 - t2 * (1.0 / 5 - t2 * (1.0 / 7))));
      } else {
        turned = std::atan2(y, x);
      }
      h.angle -= 2 * turned;
      h.w = w, h.s = s;
    }
  }
  // A vector of body i's frame (an axis, an offset) in the base frame: the body's rotation times it.
  Eigen::Vector3d to_base(int i, const Eigen::Vector3d& a) const {
    const dReal* r = state[i].rot;
    return Eigen::Vector3d(r[0] * a.x() + r[1] * a.y() + r[2] * a.z(), r[4] * a.x() + r[5] * a.y() + r[6] * a.z(),
                           r[8] * a.x() + r[9] * a.y() + r[10] * a.z());
  }

  ~Impl() {
    if (world && threading) dWorldSetStepThreadingImplementation(world, nullptr, nullptr);
    if (threading) dThreadingFreeImplementation(threading);
    if (contacts) dJointGroupDestroy(contacts);
    if (arm_space) dSpaceDestroy(arm_space);  // destroys its geoms (cleanup mode on)
    if (table) dGeomDestroy(table);
    if (world) dWorldDestroy(world);
  }

  static void near_callback(void* data, dGeomID a, dGeomID b) {
    auto* self = static_cast<Impl*>(data);
    constexpr int kMaxContacts = 4;
    dContactGeom geoms[kMaxContacts];
    const int n = dCollide(a, b, kMaxContacts, geoms, sizeof(dContactGeom));
    for (int i = 0; i < n; ++i) {
      dContact contact{};
      contact.surface.mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
      contact.surface.mu = self->options.contact_mu;
      contact.surface.soft_erp = self->options.contact_erp;
      contact.surface.soft_cfm = self->options.contact_cfm;
      contact.geom = geoms[i];
      dJointID j = dJointCreateContact(self->world, self->contacts, &contact);
      dJointAttach(j, dGeomGetBody(a), dGeomGetBody(b));
    }
    self->contacts_last_step += n;
  }
};

OdeArm::OdeArm(const RobotModel& model, const ArmKinematics& kin, const OdeArmOptions& options)
    : impl_(std::make_unique<Impl>()) {
  init_ode_once();
  Impl& m = *impl_;
  m.kin = &kin;
  m.options = options;
  const int n = kin.dof();
  m.world = dWorldCreate();
  m.threading = dThreadingAllocateSelfThreadedImplementation();
  dWorldSetStepThreadingImplementation(m.world, dThreadingImplementationGetFunctions(m.threading), m.threading);
  dWorldSetGravity(m.world, options.gravity_m_s2.x(), options.gravity_m_s2.y(), options.gravity_m_s2.z());
  m.arm_space = dSimpleSpaceCreate(nullptr);
  dSpaceSetCleanup(m.arm_space, 1);
  m.contacts = dJointGroupCreate(0);
  if (options.table) m.table = dCreatePlane(nullptr, 0, 0, 1, options.table_height_m);

  // ODE measures a hinge angle from the pose at creation and its stops must lie in (-pi, pi]; building
  // the arm at mid-range keeps every joint's range (the Panda's joint 6 spans 3.77 rad) inside that.
  m.q_zero.resize(n);
  for (int i = 0; i < n; ++i) {
    const JointModel& j = *kin.joints()[i];
    m.q_zero[i] = std::isfinite(j.lower) && std::isfinite(j.upper) ? 0.5 * (j.lower + j.upper) : 0.0;
  }
  std::vector<Eigen::Isometry3d> frames;
  kin.forward(m.q_zero, &frames);
  for (int i = 0; i < n; ++i) {
    const SegmentInertia& seg = kin.segments()[i];
    dBodyID body = dBodyCreate(m.world);
    dMass mass;
    dMassSetZero(&mass);
    const Eigen::Matrix3d& in = seg.inertia;
    // Body origin = centre of mass (ODE requires it), axes = the segment frame's.
    dMassSetParameters(&mass, seg.mass, 0, 0, 0, in(0, 0), in(1, 1), in(2, 2), in(0, 1), in(0, 2), in(1, 2));
    // A rigid body's principal moments are positive and obey the triangle inequality; ODE only checks
    // positive definiteness and would integrate an impossible body without complaint.
    const Eigen::Vector3d moments = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(in).eigenvalues();
    const double slack = 1e-9 * std::max(1e-12, moments.maxCoeff());
    if (!(moments.minCoeff() > 0) || moments[2] > moments[0] + moments[1] + slack)
      throw Error("OdeArm: the inertia of the segment moved by '" + kin.joints()[i]->name +
                  "' is not a rigid body's (principal moments " + std::to_string(moments[0]) + ", " +
                  std::to_string(moments[1]) + ", " + std::to_string(moments[2]) + " kg m^2)");
    if (!dMassCheck(&mass))
      throw Error("OdeArm: the inertia of segment '" + kin.joints()[i]->name + "' is not physically valid");
    dBodySetMass(body, &mass);
    const Eigen::Vector3d com = frames[i] * seg.com;
    dBodySetPosition(body, com.x(), com.y(), com.z());
    dMatrix3 r;
    to_ode(frames[i].linear(), r);
    dBodySetRotation(body, r);
    dBodySetGyroscopicMode(body, 1);
    m.bodies.push_back(body);
  }
  for (int i = 0; i < n; ++i) {
    const JointModel& jm = *kin.joints()[i];
    const bool revolute = jm.type == JointModel::Type::Revolute;
    dJointID joint = revolute ? dJointCreateHinge(m.world, nullptr) : dJointCreateSlider(m.world, nullptr);
    dJointAttach(joint, m.bodies[i], i == 0 ? nullptr : m.bodies[i - 1]);
    const Eigen::Vector3d axis = frames[i].linear() * jm.axis;
    const Eigen::Vector3d anchor = frames[i].translation();
    if (revolute) {
      dJointSetHingeAnchor(joint, anchor.x(), anchor.y(), anchor.z());
      dJointSetHingeAxis(joint, axis.x(), axis.y(), axis.z());
      if (std::isfinite(jm.lower) && std::isfinite(jm.upper)) {
        dJointSetHingeParam(joint, dParamLoStop, jm.lower - m.q_zero[i]);
        dJointSetHingeParam(joint, dParamHiStop, jm.upper - m.q_zero[i]);
      }
    } else {
      dJointSetSliderAxis(joint, axis.x(), axis.y(), axis.z());
      dJointSetSliderParam(joint, dParamLoStop, jm.lower - m.q_zero[i]);
      dJointSetSliderParam(joint, dParamHiStop, jm.upper - m.q_zero[i]);
    }
    m.joints.push_back(joint);
    m.revolute.push_back(revolute);
  }
  for (int i = 0; i < n; ++i)
    m.state.push_back({dBodyGetPosition(m.bodies[i]), dBodyGetRotation(m.bodies[i]), dBodyGetQuaternion(m.bodies[i]),
                       dBodyGetAngularVel(m.bodies[i])});
  for (int i = 0; i < n; ++i) {
    Impl::Hinge h;
    if (m.revolute[i]) {
      // r = the inverse of the relative rotation at creation; (p r).w = wrow . p and
      // (p r).vec . axis = srow . p for every p.
      h.axis = kin.joints()[i]->axis.normalized();
      const Eigen::Vector4d rest = m.relative_rotation(i);
      const double rw = rest[0];
      const Eigen::Vector3d rv = -rest.tail<3>();
      h.wrow << rw, -rv;
      h.srow << h.axis.dot(rv), rw * h.axis + rv.cross(h.axis);
    }
    m.hinges.push_back(h);
  }
  // Collision primitives on the bodies, offset from the centre of mass to the geometry's pose.
  for (size_t l = 0; l < model.links.size(); ++l) {
    const int s = kin.link_segment(static_cast<int>(l));
    if (s < 0) continue;  // the fixed base: nothing moves it into the table
    for (const Geometry& g : model.links[l].collisions) {
      dGeomID geom = nullptr;
      switch (g.type) {
        case Geometry::Type::Box: geom = dCreateBox(m.arm_space, g.box_size.x(), g.box_size.y(), g.box_size.z()); break;
        case Geometry::Type::Cylinder: geom = dCreateCylinder(m.arm_space, g.radius, g.length); break;
        case Geometry::Type::Sphere: geom = dCreateSphere(m.arm_space, g.radius); break;
        case Geometry::Type::Mesh: continue;  // primitives only (the project's URDF has no mesh collisions)
      }
      dGeomSetBody(geom, m.bodies[s]);
      const Eigen::Isometry3d offset =
          Eigen::Translation3d(-kin.segments()[s].com) * kin.link_in_segment(static_cast<int>(l)) * g.origin;
      dGeomSetOffsetPosition(geom, offset.translation().x(), offset.translation().y(), offset.translation().z());
      dMatrix3 r;
      to_ode(offset.linear(), r);
      dGeomSetOffsetRotation(geom, r);
      ++m.num_geoms;
    }
  }
}

OdeArm::~OdeArm() = default;

void OdeArm::set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  Impl& m = *impl_;
  const int n = m.kin->dof();
  if (q.size() != n || qd.size() != n) throw Error("OdeArm::set_state: q and qd need " + std::to_string(n) + " entries");
  std::vector<Eigen::Isometry3d> frames;
  m.kin->forward(q, &frames);
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const JointModel& jm = *m.kin->joints()[i];
    const Eigen::Vector3d com = frames[i] * m.kin->segments()[i].com;
    dBodySetPosition(m.bodies[i], com.x(), com.y(), com.z());
    dMatrix3 r;
    to_ode(frames[i].linear(), r);
    dBodySetRotation(m.bodies[i], r);
    // Rigid-chain velocities: v_com = sum over joints up to i of their contribution at this com.
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    for (int k = 0; k <= i; ++k) {
      const Eigen::Vector3d z = frames[k].linear() * m.kin->joints()[k]->axis;
      v += m.kin->joints()[k]->type == JointModel::Type::Revolute ? Eigen::Vector3d(z.cross(com - frames[k].translation()) * qd[k])
                                                                  : Eigen::Vector3d(z * qd[k]);
    }
    if (jm.type == JointModel::Type::Revolute) omega += frames[i].linear() * jm.axis * qd[i];
    dBodySetLinearVel(m.bodies[i], v.x(), v.y(), v.z());
    dBodySetAngularVel(m.bodies[i], omega.x(), omega.y(), omega.z());
    dBodySetForce(m.bodies[i], 0, 0, 0);
    dBodySetTorque(m.bodies[i], 0, 0, 0);
  }
  dJointGroupEmpty(m.contacts);
  m.contacts_last_step = 0;
  m.anchor_hinges();
}

void OdeArm::read_state(Eigen::VectorXd& q, Eigen::VectorXd& qd) {
  Impl& m = *impl_;
  const int n = m.kin->dof();
  q.resize(n);
  qd.resize(n);
  m.advance_hinges();
  for (int i = 0; i < n; ++i) {
    if (m.revolute[i]) {
      q[i] = m.q_zero[i] + m.hinges[i].angle;
      // ODE's dJointGetHingeAngleRate: the axis . (omega_child - omega_parent).
      const dReal* wa = m.state[i].omega;
      const Eigen::Vector3d z = m.to_base(i, m.hinges[i].axis);
      double rate = z.x() * wa[0] + z.y() * wa[1] + z.z() * wa[2];
      if (i > 0) {
        const dReal* wb = m.state[i - 1].omega;
        rate -= z.x() * wb[0] + z.y() * wb[1] + z.z() * wb[2];
      }
      qd[i] = rate;
    } else {
      q[i] = m.q_zero[i] + dJointGetSliderPosition(m.joints[i]);
      qd[i] = dJointGetSliderPositionRate(m.joints[i]);
    }
  }
}

void OdeArm::step(const Eigen::VectorXd& tau, double h, const Eigen::Vector3d& tool_force,
                  const Eigen::Vector3d& force_point_in_last) {
  init_ode_once();  // the stepping thread may differ from the creating one (vector envs)
  Impl& m = *impl_;
  const int n = m.kin->dof();
  for (int i = 0; i < n; ++i) {
    if (m.revolute[i])
      dJointAddHingeTorque(m.joints[i], tau[i]);
    else
      dJointAddSliderForce(m.joints[i], tau[i]);
  }
  if (tool_force.squaredNorm() > 0) {
    dBodyID last = m.bodies[n - 1];
    const Eigen::Vector3d p = force_point_in_last - m.kin->segments()[n - 1].com;
    dBodyAddForceAtRelPos(last, tool_force.x(), tool_force.y(), tool_force.z(), p.x(), p.y(), p.z());
  }
  m.contacts_last_step = 0;
  if (m.table) dSpaceCollide2(reinterpret_cast<dGeomID>(m.arm_space), m.table, &m, &Impl::near_callback);
  dWorldStep(m.world, h);
  dJointGroupEmpty(m.contacts);
}

Eigen::Isometry3d OdeArm::segment_frame(int segment) const {
  const Impl& m = *impl_;
  dBodyID b = m.bodies.at(segment);
  Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
  body.linear() = from_ode(dBodyGetRotation(b));
  const dReal* p = dBodyGetPosition(b);
  body.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  return body * Eigen::Translation3d(-m.kin->segments()[segment].com);
}

void OdeArm::gravity_torque(Eigen::VectorXd& tau) const {
  const Impl& m = *impl_;
  // A body's position is its centre of mass; the segment origin lies the rotated offset of the centre
  // of mass before it.
  m.kin->gravity_torque_of(
      [&](int i, Eigen::Vector3d& com, Eigen::Vector3d& anchor, Eigen::Vector3d& axis) {
        const dReal* p = m.state[i].pos;
        com = Eigen::Vector3d(p[0], p[1], p[2]);
        anchor = com - m.to_base(i, m.kin->segments()[i].com);
        axis = m.to_base(i, m.kin->joints()[i]->axis);
      },
      m.options.gravity_m_s2, tau);
}

int OdeArm::contacts_last_step() const { return impl_->contacts_last_step; }
int OdeArm::num_geoms() const { return impl_->num_geoms; }
const Eigen::Vector3d& OdeArm::gravity() const { return impl_->options.gravity_m_s2; }

bool OdeArm::finite() const {
  for (dBodyID b : impl_->bodies) {
    const dReal* p = dBodyGetPosition(b);
    const dReal* v = dBodyGetLinearVel(b);
    const dReal* w = dBodyGetAngularVel(b);
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(p[k]) || !std::isfinite(v[k]) || !std::isfinite(w[k])) return false;
  }
  return true;
}

int OdeArm::ode_message_count() { return g_message_count.load(); }
std::string OdeArm::last_ode_message() {
  std::lock_guard<std::mutex> lock(g_message_mutex);
  return g_last_message;
}

}  // namespace isc3
