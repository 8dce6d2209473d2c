#include "envs/panda_drive.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include "core/error.hpp"
#include "envs/ode_arm.hpp"

namespace isc3 {
namespace {

constexpr const char* kToolLink = "panda_hand_tcp";

// Franka's published joint acceleration limits (rad/s^2); URDF has no field for them.
const double kPandaAccelLimits[7] = {15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0};

// The "ready" posture of Franka's examples: the start of the home-pose search and the null-space target
// that decides where the redundant joint sits.
Eigen::VectorXd ready_posture() {
  Eigen::VectorXd q(7);
  q << 0.0, -M_PI / 4, 0.0, -3 * M_PI / 4, 0.0, M_PI / 2, M_PI / 4;
  return q;
}

// Hand pointing down: TCP z along -z of the base, TCP x along base x.
Eigen::Matrix3d hand_down() { return Eigen::Vector3d(1, -1, -1).asDiagonal(); }

}  // namespace

DriveParams DriveParams::from_config(const Config& config) {
  DriveParams p;
  p.slot_hz = config.time.slot_hz;
  p.substeps = static_cast<int>(config.time.substeps);
  p.v_max_m_s = config.control.v_max_m_s;
  p.a_max_m_s2 = config.control.a_max_m_s2;
  const DriveConfig& d = config.drive;
  p.joint_bandwidth_hz = d.joint_bandwidth_hz;
  p.joint_damping_ratio = d.joint_damping_ratio;
  p.ik_damping = d.ik_damping;
  p.orientation_gain_s = d.orientation_gain_s;
  p.nullspace_gain_s = d.nullspace_gain_s;
  p.hand_tilt_length_m = d.hand_tilt_length_m > 0 ? d.hand_tilt_length_m : INFINITY;
  p.limit_margin_rad = d.limit_margin_rad;
  p.table = d.table;
  for (int k = 0; k < 3; ++k) {
    p.walls_lo_m[k] = config.spaces.workspace_origin_m[k] + 1e-3 * config.spaces.panda_lo_mm[k] - p.wall_margin_m;
    p.walls_hi_m[k] = config.spaces.workspace_origin_m[k] + 1e-3 * config.spaces.panda_hi_mm[k] + p.wall_margin_m;
  }
  return p;
}

struct PandaDrive::Impl {
  DriveParams params;
  ArmKinematics kin;
  OdeArm arm;
  Eigen::Vector3d origin_m;
  int n = 7;
  double slot_s = 0, h_s = 0;
  double kp_s2 = 0, kd_s = 0;
  Eigen::VectorXd q_home, lower, upper, dq_max, ddq_max, tau_max;
  Eigen::Vector3d tcp_in_last;  // TCP in the last segment's frame

  // State.
  Eigen::VectorXd q, dq, q_ref, dq_target, dq_target_prev, tau;
  Eigen::Vector3d v_prev = Eigen::Vector3d::Zero();
  Eigen::Isometry3d hand = Eigen::Isometry3d::Identity();
  Eigen::Vector3d hand_velocity = Eigen::Vector3d::Zero();
  DriveStats stats;
  bool healthy = true;

  // Everything a slot computes into, sized once in the constructor: step_slot allocates nothing.
  struct Workspace {
    std::vector<Eigen::Isometry3d> frames;  // segment frames (forward kinematics, inertia); after
                                            // update_hand those of the current q
    Matrix6Xd jacobian;                     // of the TCP at the pose of update_hand
    Eigen::Matrix3Xd angular_rows;          // drop_rotation_about's projected rows
    Eigen::Matrix<double, Eigen::Dynamic, 3> walls_u;  // joint velocity per unit hand velocity (apply_walls)
    Matrix6Xd jacobian_free;                // the Jacobian without the held joints' columns
    Eigen::VectorXd stop_lo, stop_hi;       // joint velocities that reach the stops in one slot
    Eigen::VectorXd held;                   // velocities of the joints held at their stops
    std::vector<bool> held_mask;
    Eigen::VectorXd pull, pull_free;        // null-space pull to the home posture (all, free joints)
    Eigen::VectorXd pull_projected;         // the pull with its task-space part removed
    Eigen::VectorXd dq_new, change;         // the new velocity target; its change from the last one
    Eigen::MatrixXd inertia;                // M(q), once per slot
    Eigen::VectorXd tau_gravity, dq_ref, accel_ref;  // per substep

    explicit Workspace(int n)
        : frames(n), jacobian(6, n), angular_rows(3, n), walls_u(n, 3), jacobian_free(6, n), stop_lo(n), stop_hi(n),
          held(n), held_mask(n), pull(n), pull_free(n), pull_projected(n), dq_new(n), change(n), inertia(n, n),
          tau_gravity(n), dq_ref(n), accel_ref(n) {}
  };
  Workspace ws;

  Impl(const Config& config, const RobotModel& model, const DriveParams& p)
      : params(p), kin(model, kToolLink), arm(model, kin, [&] {
          OdeArmOptions o;
          o.table = p.table;
          o.table_height_m = p.table_height_m;
          return o;
        }()),
        ws(kin.dof()) {
    n = kin.dof();
    if (n != 7) throw Error("PandaDrive: the model has " + std::to_string(n) + " movable joints, the Panda has 7");
    if (!(p.slot_hz > 0) || p.substeps < 1) throw Error("PandaDrive: slot_hz must be > 0 and substeps >= 1");
    slot_s = 1.0 / p.slot_hz;
    h_s = slot_s / p.substeps;
    origin_m = Eigen::Vector3d(config.spaces.workspace_origin_m[0], config.spaces.workspace_origin_m[1],
                               config.spaces.workspace_origin_m[2]);
    lower.resize(n), upper.resize(n), dq_max.resize(n), ddq_max.resize(n), tau_max.resize(n);
    for (int i = 0; i < n; ++i) {
      const JointModel& j = *kin.joints()[i];
      lower[i] = j.lower, upper[i] = j.upper, dq_max[i] = j.velocity, tau_max[i] = j.effort;
      ddq_max[i] = kPandaAccelLimits[i];
      if (!(dq_max[i] > 0) || !(tau_max[i] > 0))
        throw Error("PandaDrive: joint '" + j.name + "' needs positive velocity and effort limits");
    }
    const Eigen::Isometry3d tool0 = kin.forward(Eigen::VectorXd::Zero(n), &ws.frames);
    tcp_in_last = ws.frames[n - 1].inverse() * tool0.translation();
    if (!(p.hand_tilt_length_m > 0)) throw Error("PandaDrive: hand_tilt_length_m must be > 0 (inf: straight down)");

    // Home: TCP on the workspace origin, pointing down, the redundancy resolved towards "ready".
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
    target.linear() = hand_orientation_at(origin_m);
    target.translation() = origin_m;
    const auto ik = kin.solve_pose(target, ready_posture(), ready_posture(), p.limit_margin_rad, 2000, 1e-9);
    if (!ik.converged)
      throw Error("PandaDrive: the workspace origin (" + std::to_string(origin_m.x()) + ", " +
                  std::to_string(origin_m.y()) + ", " + std::to_string(origin_m.z()) +
                  ") m (spaces.workspace_origin_m) is out of reach with the hand pointing down (IK residual " +
                  std::to_string(ik.position_error_m * 1e3) + " mm)");
    q_home = ik.q;

    // Joint PD in acceleration units, scaled by the joint-space inertia M(q) (updated once per slot):
    // tau = M(q) (w^2 (q_ref - q) + 2 zeta w (dq_ref - dq)) + g(q). Every mode of the coupled chain then
    // gets the same natural frequency; diagonal gains would make the light mode of nearly aligned
    // joints 1 and 3 (q2 near 0 at home) unstable at the physics step.
    const double w = 2 * M_PI * p.joint_bandwidth_hz;
    kp_s2 = w * w;
    kd_s = 2 * p.joint_damping_ratio * w;
    reset(q_home);
  }

  // The hand axis at TCP position p: tilted outwards from straight down by atan(r / L), r the
  // horizontal distance of p from the vertical through the workspace origin, L = hand_tilt_length_m
  // (straight down at the origin and everywhere with L = inf).
  Eigen::Vector3d tilt_direction(const Eigen::Vector3d& p) const {
    return Eigen::Vector3d((p.x() - origin_m.x()) / params.hand_tilt_length_m, (p.y() - origin_m.y()) / params.hand_tilt_length_m, -1);
  }
  Eigen::Vector3d hand_axis_at(const Eigen::Vector3d& p) const {
    if (!std::isfinite(params.hand_tilt_length_m)) return Eigen::Vector3d(0, 0, -1);
    return tilt_direction(p).normalized();
  }
  // The full hand frame there: "down" (TCP x = base x) turned by the smallest rotation onto the axis.
  Eigen::Matrix3d hand_orientation_at(const Eigen::Vector3d& p) const {
    return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(0, 0, -1), hand_axis_at(p)).toRotationMatrix() * hand_down();
  }

  void reset(const Eigen::VectorXd& q0) {
    if (q0.size() != n) throw Error("PandaDrive::reset: q needs 7 entries");
    for (int i = 0; i < n; ++i)
      if (!(q0[i] >= lower[i] && q0[i] <= upper[i]))
        throw Error("PandaDrive::reset: q[" + std::to_string(i) + "] = " + std::to_string(q0[i]) + " is outside [" +
                    std::to_string(lower[i]) + ", " + std::to_string(upper[i]) + "]");
    arm.set_state(q0, Eigen::VectorXd::Zero(n));
    arm.read_state(q, dq);
    q_ref = q0;
    dq_target = Eigen::VectorXd::Zero(n);
    dq_target_prev = Eigen::VectorXd::Zero(n);
    tau = Eigen::VectorXd::Zero(n);
    v_prev.setZero();
    stats = DriveStats{};
    healthy = true;
    update_hand();
  }

  void update_hand() {
    hand = kin.forward_and_jacobian(q, ws.jacobian, ws.frames);
    hand_velocity = ws.jacobian.topRows<3>() * dq;
  }

  // Largest speed towards a wall d metres away with which the hand can still stop before it, given
  // the deceleration a and the command-to-motion latency t: v t + v^2 / (2 a) <= d. At or past the
  // wall (d <= 0) the hand must come back, at -d / floor_return_s.
  double allowed_speed(double d, double a) const {
    if (d <= 0) return d / params.floor_return_s;
    const double t = params.floor_latency_s;
    return a * (std::sqrt(t * t + 2 * d / a) - t);
  }

  // The software floor and walls as braking constraints: the velocity towards each is bounded so that
  // the hand can still stop before it with the deceleration the joints give along that axis in this
  // pose (the joint acceleration limits, not the Cartesian 13 m/s^2, bind: about 4 m/s^2 when joint 2
  // carries a descent) and after the latency of the drive (command hold, ramp, joint loop).
  // u.col(k) is the joint velocity of a unit hand velocity along base axis k.
  void apply_walls(Eigen::Vector3d& v, const Eigen::Matrix<double, Eigen::Dynamic, 3>& u) const {
    Eigen::Vector3d lo = params.walls_lo_m, hi = params.walls_hi_m;
    lo.z() = std::max(lo.z(), params.table_height_m + params.min_tcp_height_m);
    const Eigen::Vector3d p = hand.translation();
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(lo[k]) && !std::isfinite(hi[k])) continue;
      double a = params.a_max_m_s2;
      for (int i = 0; i < n; ++i) a = std::min(a, ddq_max[i] / std::max(std::abs(u(i, k)), 1e-12));
      a *= params.floor_braking_fraction;
      if (std::isfinite(lo[k])) v[k] = std::max(v[k], -allowed_speed(p[k] - lo[k], a));
      if (std::isfinite(hi[k])) v[k] = std::min(v[k], allowed_speed(hi[k] - p[k], a));
    }
  }

  // Hand velocity -> joint velocity targets within the limits (the floor and walls applied to v first).
  // A joint that the solution would drive through its stop (the position limit shrunk by the margin)
  // is held at the stop and the task is solved again with the other joints, so the hand keeps the
  // commanded direction as far as the free joints allow; clamping the solution afterwards instead
  // moves the hand somewhere else, and at the stretched-arm edge of the workspace that let the
  // orientation error grow and the arm fold over under its own weight.
  void solve_ik(Eigen::Vector3d& v) {
    Matrix6Xd &jacobian = ws.jacobian, &jacobian_free = ws.jacobian_free;
    Eigen::VectorXd &stop_lo = ws.stop_lo, &stop_hi = ws.stop_hi, &held = ws.held;
    Eigen::VectorXd &pull = ws.pull, &pull_free = ws.pull_free, &dq_new = ws.dq_new, &change = ws.change;
    std::vector<bool>& held_mask = ws.held_mask;
    Vector6d twist;
    if (!params.hold_yaw) ArmKinematics::drop_rotation_about(hand.linear().col(2), jacobian, ws.angular_rows);
    {
      Eigen::Matrix<double, 6, 6> a = jacobian * jacobian.transpose();
      a.diagonal().array() += params.ik_damping * params.ik_damping;
      Eigen::Matrix<double, 6, 3> unit = Eigen::Matrix<double, 6, 3>::Zero();
      unit.topRows<3>().setIdentity();
      ws.walls_u.noalias() = jacobian.transpose() * a.llt().solve(unit);
      apply_walls(v, ws.walls_u);
    }
    // The axis target moves with the hand; its rate is not fed forward (the orientation loop follows
    // at orientation_gain_s; feeding it forward cut the gain trade-off's ringing at K_max by a third).
    const Eigen::Vector3d z_t = hand_axis_at(hand.translation());
    if (params.hold_yaw) {
      twist << v, params.orientation_gain_s * ArmKinematics::rotation_error(hand_orientation_at(hand.translation()), hand.linear());
    } else {
      const Eigen::Vector3d z = hand.linear().col(2);
      twist << v, params.orientation_gain_s * z.cross(z_t);
    }
    for (int i = 0; i < n; ++i) {
      const double lo = lower[i] + params.limit_margin_rad, hi = upper[i] - params.limit_margin_rad;
      stop_lo[i] = std::min(0.0, (lo - q_ref[i]) / slot_s);
      stop_hi[i] = std::max(0.0, (hi - q_ref[i]) / slot_s);
    }
    pull = params.nullspace_gain_s * (q_home - q);
    held.setZero(n);
    held_mask.assign(n, false);
    for (int pass = 0; pass < n; ++pass) {
      jacobian_free = jacobian;
      pull_free = pull;
      for (int i = 0; i < n; ++i)
        if (held_mask[i]) jacobian_free.col(i).setZero(), pull_free[i] = 0;
      Eigen::Matrix<double, 6, 6> a = jacobian_free * jacobian_free.transpose();
      a.diagonal().array() += params.ik_damping * params.ik_damping;
      const Vector6d rest = twist - jacobian * held;
      dq_new.noalias() = jacobian_free.transpose() * a.llt().solve(rest);
      // Null-space pull towards the home posture. Its projection uses an almost undamped inverse: the
      // task-space leak of a damped projector is lambda^2 (J J^T + lambda^2)^-1 J pull, which would
      // make a still hand creep by centimetres over seconds.
      Eigen::Matrix<double, 6, 6> a_exact = jacobian_free * jacobian_free.transpose();
      a_exact.diagonal().array() += 1e-10;
      ws.pull_projected.noalias() = pull_free - jacobian_free.transpose() * a_exact.ldlt().solve(jacobian_free * pull_free);
      dq_new += ws.pull_projected;
      dq_new += held;
      bool changed = false;
      for (int i = 0; i < n; ++i) {
        if (held_mask[i] || (dq_new[i] >= stop_lo[i] && dq_new[i] <= stop_hi[i])) continue;
        held[i] = std::clamp(dq_new[i], stop_lo[i], stop_hi[i]);
        held_mask[i] = true;
        changed = true;
      }
      if (!changed) break;
    }

    // Velocity limits: scale the whole vector, which keeps the hand's direction.
    double scale = 1.0;
    for (int i = 0; i < n; ++i)
      scale = std::min(scale, params.velocity_fraction * dq_max[i] / std::max(std::abs(dq_new[i]), 1e-12));
    dq_new *= scale;
    // Acceleration limits, again as one scale on the change.
    change = dq_new - dq_target;
    double accel_scale = 1.0;
    for (int i = 0; i < n; ++i)
      accel_scale = std::min(accel_scale, ddq_max[i] * slot_s / std::max(std::abs(change[i]), 1e-12));
    dq_new = dq_target + accel_scale * change;
    // Position limits, again after the acceleration limit moved the target.
    for (int i = 0; i < n; ++i) dq_new[i] = std::clamp(dq_new[i], stop_lo[i], stop_hi[i]);
    dq_target_prev = dq_target;
    dq_target = dq_new;
  }

  void step_slot(const Eigen::Vector3d& v_cmd, const Eigen::Vector3d& force) {
    if (!v_cmd.allFinite()) throw Error("PandaDrive::step_slot: the hand velocity command is not finite");
    if (!force.allFinite()) throw Error("PandaDrive::step_slot: the disturbance force is not finite");
    if (!healthy) return;  // a diverged simulation stays put; the caller sees healthy() == false
    // Cartesian limits: speed, then the change of velocity per slot.
    Eigen::Vector3d v = v_cmd;
    if (v.norm() > params.v_max_m_s) v *= params.v_max_m_s / v.norm();
    Eigen::Vector3d dv = v - v_prev;
    const double dv_max = params.a_max_m_s2 * slot_s;
    if (dv.norm() > dv_max) dv *= dv_max / dv.norm();
    v = v_prev + dv;
    solve_ik(v);
    v_prev = v;
    // ws.frames are update_hand's, at this q: M(q) reuses them.
    kin.mass_matrix_at(ws.frames, ws.inertia);
    const int substeps = params.substeps;
    for (int k = 1; k <= substeps; ++k) {
      // The joint reference ramps from the last slot's velocity target to this one's (the smooth
      // command a 1 kHz joint interface expects) and integrates into the position reference.
      const double alpha = static_cast<double>(k) / substeps;
      Eigen::VectorXd& dq_ref = ws.dq_ref;
      dq_ref = dq_target_prev + alpha * (dq_target - dq_target_prev);
      q_ref += dq_ref * h_s;
      for (int i = 0; i < n; ++i) {
        q_ref[i] = std::clamp(q_ref[i], q[i] - params.max_tracking_error_rad, q[i] + params.max_tracking_error_rad);
        q_ref[i] = std::clamp(q_ref[i], lower[i] + 0.5 * params.limit_margin_rad, upper[i] - 0.5 * params.limit_margin_rad);
      }
      // g from the segments' poses in ODE, which equal the forward kinematics of the joint angles
      // read back to 1e-7 mm (docs/panda.md): no forward kinematics per substep.
      arm.gravity_torque(ws.tau_gravity);
      ws.accel_ref = kp_s2 * (q_ref - q) + kd_s * (dq_ref - dq);
      ws.tau_gravity.noalias() += ws.inertia * ws.accel_ref;
      for (int i = 0; i < n; ++i) {
        const double t = ws.tau_gravity[i];
        tau[i] = std::clamp(t, -tau_max[i], tau_max[i]);
        if (tau[i] != t) ++stats.torque_saturations;
        stats.max_torque_ratio = std::max(stats.max_torque_ratio, std::abs(tau[i]) / tau_max[i]);
      }
      arm.step(tau, h_s, force, tcp_in_last);
      if (arm.contacts_last_step() > 0) ++stats.contact_substeps;
      arm.read_state(q, dq);
      for (int i = 0; i < n; ++i) {
        stats.max_velocity_ratio = std::max(stats.max_velocity_ratio, std::abs(dq[i]) / dq_max[i]);
        stats.min_limit_distance_rad = std::min(stats.min_limit_distance_rad, std::min(q[i] - lower[i], upper[i] - q[i]));
      }
    }
    ++stats.slots;
    healthy = q.allFinite() && dq.allFinite() && arm.finite() && (dq.array().abs() <= 2 * dq_max.array()).all();
    if (healthy) update_hand();
  }
};

PandaDrive::PandaDrive(const Config& config, const RobotModel& model)
    : PandaDrive(config, model, DriveParams::from_config(config)) {}
PandaDrive::PandaDrive(const Config& config, const RobotModel& model, const DriveParams& params)
    : impl_(std::make_unique<Impl>(config, model, params)) {}
PandaDrive::~PandaDrive() = default;
PandaDrive::PandaDrive(PandaDrive&&) noexcept = default;
PandaDrive& PandaDrive::operator=(PandaDrive&&) noexcept = default;

void PandaDrive::reset() { impl_->reset(impl_->q_home); }
void PandaDrive::reset(const Eigen::VectorXd& q) { impl_->reset(q); }
void PandaDrive::reset_hand_mm(const Eigen::Vector3d& hand_mm) { impl_->reset(solve_hand_mm(hand_mm)); }

Eigen::VectorXd PandaDrive::solve_hand_mm(const Eigen::Vector3d& hand_mm) const {
  const Impl& m = *impl_;
  if (!hand_mm.allFinite()) throw Error("PandaDrive::solve_hand_mm: the hand position is not finite");
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation() = m.origin_m + hand_mm * 1e-3;
  target.linear() = m.hand_orientation_at(target.translation());
  // Half the IK margin, as the joint controller allows: the far top corners of the Panda box need it.
  const auto ik = m.kin.solve_pose(target, m.q_home, m.q_home, 0.5 * m.params.limit_margin_rad, 3000, 1e-6, !m.params.hold_yaw);
  if (!ik.converged)
    throw Error("PandaDrive: the hand position (" + std::to_string(hand_mm.x()) + ", " + std::to_string(hand_mm.y()) +
                ", " + std::to_string(hand_mm.z()) + ") mm is out of reach with the hand on its axis (IK residual " +
                std::to_string(ik.position_error_m * 1e3) + " mm)");
  return ik.q;
}
void PandaDrive::step_slot(const Eigen::Vector3d& v, const Eigen::Vector3d& f) { impl_->step_slot(v, f); }
Eigen::Vector3d PandaDrive::hand_position_mm() const { return (impl_->hand.translation() - impl_->origin_m) * 1e3; }
Eigen::Vector3d PandaDrive::hand_position_m() const { return impl_->hand.translation(); }
Eigen::Vector3d PandaDrive::hand_velocity_m_s() const { return impl_->hand_velocity; }
Eigen::Isometry3d PandaDrive::hand_pose() const { return impl_->hand; }
Eigen::Vector3d PandaDrive::workspace_origin_m() const { return impl_->origin_m; }
Eigen::Vector3d PandaDrive::hand_axis_at_mm(const Eigen::Vector3d& hand_mm) const {
  return impl_->hand_axis_at(impl_->origin_m + hand_mm * 1e-3);
}
Eigen::Vector3d PandaDrive::commanded_velocity_m_s() const { return impl_->v_prev; }
const Eigen::VectorXd& PandaDrive::q() const { return impl_->q; }
const Eigen::VectorXd& PandaDrive::dq() const { return impl_->dq; }
const Eigen::VectorXd& PandaDrive::torque() const { return impl_->tau; }
const Eigen::VectorXd& PandaDrive::q_home() const { return impl_->q_home; }
bool PandaDrive::healthy() const { return impl_->healthy; }
const DriveStats& PandaDrive::stats() const { return impl_->stats; }
const DriveParams& PandaDrive::params() const { return impl_->params; }
const ArmKinematics& PandaDrive::kinematics() const { return impl_->kin; }
const OdeArm& PandaDrive::physics() const { return impl_->arm; }
OdeArm& PandaDrive::physics() { return impl_->arm; }
double PandaDrive::slot_s() const { return impl_->slot_s; }

}  // namespace isc3
