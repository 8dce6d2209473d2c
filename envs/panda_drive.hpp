#pragma once
// The drive system G of docs/spec.md §3.8: a commanded hand velocity (m/s, robot base frame) moves the Panda
// in ODE, one slot at a time.
//
//   v_cmd --Cartesian limits (|v| <= 1.7 m/s, |dv/dt| <= 13 m/s^2, per slot; a software floor keeps the
//        TCP min_tcp_height_m above the table, as Franka's Cartesian safety limits would)--> v
//   v --damped-least-squares IK (6-D: v and an orientation correction holding the hand axis on its field,
//        null-space pull to the home posture)--> dq_target, scaled into the joint velocity and
//        acceleration limits and stopped short of the position limits
//   per physics substep (10 per 120 Hz slot = 1200 Hz): dq_ref ramps to dq_target, q_ref integrates it,
//   tau = Kp (q_ref - q) + Kd (dq_ref - dq) + g(q), clamped to the Panda's torque limits -> ODE step.
//
// Panda space: hand_position_mm() is the TCP relative to the workspace origin (config
// spaces.workspace_origin_m, robot base frame) in mm. The home pose puts the TCP on that origin,
// pointing down (TCP z = -base z, TCP x = base x); elsewhere the hand axis tilts outwards by atan(r / L)
// (hand_tilt_length_m); poses set by reset_hand_mm are on that axis with the yaw
// the IK finds nearest the home posture.
#include <cmath>
#include <memory>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/config.hpp"
#include "core/robot/robot_model.hpp"
#include "envs/kinematics.hpp"

namespace isc3 {

class OdeArm;

// Controller constants of the drive (config section [drive]; see docs/panda.md for the choices).
struct DriveParams {
  double slot_hz = 120;                 // command rate (one step_slot per slot)
  int substeps = 10;                    // physics steps (and joint-controller updates) per slot
  double v_max_m_s = 1.7;               // Cartesian limits of the hand
  double a_max_m_s2 = 13.0;
  double joint_bandwidth_hz = 10.0;     // natural frequency of the joint PD loops
  double joint_damping_ratio = 1.0;
  double ik_damping = 0.02;             // lambda of the damped least squares (m, rad)
  double orientation_gain_s = 10.0;     // 1/s, turns the hand's orientation error into angular velocity
  bool hold_yaw = false;                // false: only the hand axis is held, the yaw about it
                                        // axis is redundancy (needed to reach the box's far top corners)
  double hand_tilt_length_m = INFINITY; // the hand axis tilts outwards by atan(r / L), r the horizontal
                                        // distance from the workspace origin (inf: straight down)
  double nullspace_gain_s = 1.0;        // 1/s, pull of the redundant joint towards the home posture
  double limit_margin_rad = 0.05;       // the IK keeps q_ref this far inside the joint limits
  double velocity_fraction = 0.95;      // dq_target stays within this fraction of the velocity limits
  double max_tracking_error_rad = 0.05; // q_ref never runs further than this ahead of q (anti wind-up)
  double min_tcp_height_m = 0.02;       // software floor: commands never take the TCP below this height
                                        // above the table (the finger tips reach 7 mm below the TCP);
                                        // -inf disables it (contacts then come from pushing into the table)
  // Software walls (base frame, m): the hand stays inside [walls_lo_m, walls_hi_m] (and above the
  // floor), braking in time as for the floor. from_config puts them wall_margin_m outside the Panda
  // box: noisy targets far outside the box would otherwise drive the arm to its stretched edge.
  double wall_margin_m = 0.05;
  Eigen::Vector3d walls_lo_m = Eigen::Vector3d::Constant(-INFINITY);
  Eigen::Vector3d walls_hi_m = Eigen::Vector3d::Constant(INFINITY);
  double floor_braking_fraction = 0.5;  // the braking uses this share of the deceleration the joint
                                        // acceleration limits allow (the rest: the hand's other motion)
  double floor_latency_s = 0.025;       // command-to-motion delay the braking allows for
  double floor_return_s = 0.1;          // past a wall, the hand returns at (distance past it) / this
  bool table = true;                    // a table plane that the arm can hit
  double table_height_m = 0.0;          // table top in the base frame (the base stands on it)

  static DriveParams from_config(const Config& config);
};

struct DriveStats {
  double max_torque_ratio = 0;          // max |tau_i| / tau_max_i seen since reset
  double max_velocity_ratio = 0;        // max |dq_i| / dq_max_i
  double min_limit_distance_rad = 1e9;  // closest approach of q to a joint limit
  long torque_saturations = 0;          // substep-joint pairs clamped at the torque limit
  long contact_substeps = 0;            // substeps with a table contact
  long slots = 0;
};

class PandaDrive {
 public:
  // Rates from config.time (slot_hz, substeps); other constants from config.drive and config.control.
  PandaDrive(const Config& config, const RobotModel& model);
  PandaDrive(const Config& config, const RobotModel& model, const DriveParams& params);
  ~PandaDrive();
  PandaDrive(PandaDrive&&) noexcept;
  PandaDrive& operator=(PandaDrive&&) noexcept;

  // Back to the home pose at rest (or to q, within limits); clears all controller state and stats.
  void reset();
  void reset(const Eigen::VectorXd& q);
  // At rest with the TCP at hand_mm (Panda space), on the held axis; throws isc3::Error if out of reach.
  void reset_hand_mm(const Eigen::Vector3d& hand_mm);
  // Joint positions that put the TCP at hand_mm on the held axis (IK from the home posture).
  Eigen::VectorXd solve_hand_mm(const Eigen::Vector3d& hand_mm) const;

  // One slot: hold the hand velocity command (m/s, base frame) for 1/slot_hz seconds, with an optional
  // external force (N, base frame) on the TCP during the slot.
  void step_slot(const Eigen::Vector3d& hand_velocity_cmd_m_s,
                 const Eigen::Vector3d& disturbance_force_n = Eigen::Vector3d::Zero());

  Eigen::Vector3d hand_position_mm() const;  // Panda space: TCP - workspace origin, mm
  Eigen::Vector3d hand_position_m() const;   // TCP in the base frame
  Eigen::Vector3d hand_velocity_m_s() const; // TCP velocity, base frame
  Eigen::Isometry3d hand_pose() const;       // TCP frame in the base frame
  Eigen::Vector3d workspace_origin_m() const;
  Eigen::Vector3d hand_axis_at_mm(const Eigen::Vector3d& hand_mm) const;  // the held hand axis there (unit)
  Eigen::Vector3d commanded_velocity_m_s() const;  // the command after the Cartesian limits

  const Eigen::VectorXd& q() const;          // joint positions (rad), from ODE
  const Eigen::VectorXd& dq() const;         // joint rates (rad/s)
  const Eigen::VectorXd& torque() const;     // torques applied in the last substep (N m)
  const Eigen::VectorXd& q_home() const;
  bool healthy() const;                      // finite state, rates within 2x the limits
  const DriveStats& stats() const;
  const DriveParams& params() const;
  const ArmKinematics& kinematics() const;
  const OdeArm& physics() const;             // for tests and benchmarks
  OdeArm& physics();
  double slot_s() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace isc3
