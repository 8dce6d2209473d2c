#pragma once
// A serial arm in ODE (double precision), built from a RobotModel: one body per movable joint (fixed
// children merged in, ArmKinematics' segments), hinge or slider joints with the URDF limits as stops,
// the URDF collision primitives, and an optional table plane under the base. ODE stays in ode_arm.cpp.
//
// ODE's error and debug messages become isc3::Error exceptions (never abort the process); its info
// messages are counted and the last one kept (ode_messages()).
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "envs/kinematics.hpp"

namespace isc3 {

struct OdeArmOptions {
  bool table = true;             // a plane at table_height_m that the arm's collision geometry hits
  double table_height_m = 0.0;   // the base stands on the table
  double contact_mu = 0.6;       // Coulomb friction with the table
  double contact_erp = 0.2, contact_cfm = 1e-5;
  Eigen::Vector3d gravity_m_s2{0, 0, -9.81};
};

class OdeArm {
 public:
  OdeArm(const RobotModel& model, const ArmKinematics& kinematics, const OdeArmOptions& options = {});
  ~OdeArm();
  OdeArm(const OdeArm&) = delete;
  OdeArm& operator=(const OdeArm&) = delete;

  // Places every body at FK(q) with the velocities of qd (joint rates), clears contacts.
  void set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  // Joint positions and rates as ODE sees them. A hinge's angle is followed from the last reading (or
  // set_state) by the small turn since then, which needs no atan2 (docs/panda.md, "Reading the joints"):
  // it equals ODE's dJointGetHingeAngle to the joint's constraint error, and is continuous past +-pi.
  void read_state(Eigen::VectorXd& q, Eigen::VectorXd& qd);
  // One ODE step of h seconds (dWorldStep) with joint torques tau (N m / N) and an optional force
  // (N, base frame) applied at a point fixed in the last segment (segment frame coordinates).
  void step(const Eigen::VectorXd& tau, double h, const Eigen::Vector3d& tool_force = Eigen::Vector3d::Zero(),
            const Eigen::Vector3d& force_point_in_last = Eigen::Vector3d::Zero());
  // Segment (joint child link) frames from the ODE bodies, base frame.
  Eigen::Isometry3d segment_frame(int segment) const;
  // The joint torques that hold the arm against gravity at the bodies' present poses (the same sums as
  // ArmKinematics::gravity_torque_at, from ODE's centres of mass and rotations).
  void gravity_torque(Eigen::VectorXd& tau) const;
  int contacts_last_step() const;
  int num_geoms() const;
  bool finite() const;
  const Eigen::Vector3d& gravity() const;

  // ODE info messages seen so far in this process (warnings that ODE does not treat as errors).
  static int ode_message_count();
  static std::string last_ode_message();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace isc3
