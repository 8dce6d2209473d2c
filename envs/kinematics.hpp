#pragma once
// Kinematics and gravity of a serial arm read from a RobotModel, in Eigen (no ODE here).
// The chain runs from the model's root (the fixed base) to a tool link. Links hanging off the chain by
// fixed joints (the Panda's hand and fingers) are merged into the segment of the movable joint above
// them, which is also how the ODE world builds its bodies.
//
// Frames: everything in the robot base frame (metres, radians). Segment i is the rigid group moved by
// movable joint i; its frame is the child frame of that joint.
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/robot/robot_model.hpp"

namespace isc3 {

using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

struct SegmentInertia {
  double mass = 0;                                  // kg, the merged links
  Eigen::Vector3d com = Eigen::Vector3d::Zero();    // in the segment frame (m)
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about com, segment-frame axes (kg m^2)
};

class ArmKinematics {
 public:
  // Throws isc3::Error if tool_link is missing or a movable joint lies off the base-to-tool path.
  ArmKinematics(const RobotModel& model, const std::string& tool_link);

  int dof() const { return dof_; }
  // Per movable joint, in chain order.
  const std::vector<const JointModel*>& joints() const { return joints_; }
  const std::vector<SegmentInertia>& segments() const { return segments_; }
  // Pose of each model link relative to its segment frame (segment -1 = base); constant.
  int link_segment(int link) const { return link_segment_[link]; }
  const Eigen::Isometry3d& link_in_segment(int link) const { return link_in_segment_[link]; }

  // Forward kinematics: fills the segment frames (dof) and returns the tool pose.
  Eigen::Isometry3d forward(const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>* segment_frames = nullptr) const;
  // Geometric Jacobian of the tool point (rows: linear velocity, angular velocity; base frame).
  Matrix6Xd jacobian(const Eigen::VectorXd& q) const;
  // Both at once (one forward pass).
  Eigen::Isometry3d forward_and_jacobian(const Eigen::VectorXd& q, Matrix6Xd& jacobian) const;
  // The same with the segment frames left in frames: no allocation once jacobian and frames have their sizes.
  Eigen::Isometry3d forward_and_jacobian(const Eigen::VectorXd& q, Matrix6Xd& jacobian,
                                         std::vector<Eigen::Isometry3d>& frames) const;
  // Joint torques that hold the arm still against gravity g (base frame, m/s^2).
  Eigen::VectorXd gravity_torque(const Eigen::VectorXd& q, const Eigen::Vector3d& g) const;
  // The same from segment frames (a forward pass at q, or the simulated bodies' poses, which the drive
  // uses every substep), without allocating once tau has its size.
  void gravity_torque_at(const std::vector<Eigen::Isometry3d>& frames, const Eigen::Vector3d& g, Eigen::VectorXd& tau) const;
  // The same from wherever the segments are: pose(i, com, anchor, axis) gives segment i's centre of mass,
  // its joint's anchor (the segment frame's origin) and its joint's axis, base frame.
  template <class SegmentPose>
  void gravity_torque_of(SegmentPose&& pose, const Eigen::Vector3d& g, Eigen::VectorXd& tau) const {
    tau.resize(dof_);
    // Backward sums of mass and first moment: the gravity wrench of everything beyond joint i.
    double mass_beyond = 0;
    Eigen::Vector3d moment_beyond = Eigen::Vector3d::Zero(), com, anchor, axis;
    for (int i = dof_ - 1; i >= 0; --i) {
      pose(i, com, anchor, axis);
      mass_beyond += segments_[i].mass;
      moment_beyond += segments_[i].mass * com;
      if (joints_[i]->type == JointModel::Type::Revolute)
        tau[i] = -axis.dot((moment_beyond - mass_beyond * anchor).cross(g));
      else
        tau[i] = -axis.dot(mass_beyond * g);
    }
  }
  // Joint-space inertia matrix M(q) (dof x dof), from the segment inertias.
  Eigen::MatrixXd mass_matrix(const Eigen::VectorXd& q) const;
  // The same from the segment frames of a forward pass at q, into m without allocating once m has its
  // size (the drive calls it every slot with update_hand's frames).
  void mass_matrix_at(const std::vector<Eigen::Isometry3d>& frames, Eigen::MatrixXd& m) const;

  // Damped least squares: dq = J^T (J J^T + lambda^2 W)^-1 x_dot, with J the 6 x dof Jacobian.
  static Eigen::VectorXd damped_least_squares(const Matrix6Xd& jacobian, const Vector6d& twist, double lambda);

  struct IkResult {
    Eigen::VectorXd q;
    double position_error_m = 0, orientation_error_rad = 0;
    int iterations = 0;
    bool converged = false;
  };
  // Pose inverse kinematics by iterated damped least squares from q_start, staying inside the joint
  // limits shrunk by margin_rad, with a null-space pull towards q_posture.
  // yaw_free: only the tool's z axis must match the target's (the rotation about it is left to the
  // null space), as for a hand that must point down.
  IkResult solve_pose(const Eigen::Isometry3d& target, const Eigen::VectorXd& q_start,
                      const Eigen::VectorXd& q_posture, double margin_rad = 0.05, int max_iterations = 500,
                      double tolerance_m = 1e-7, bool yaw_free = false) const;

  // For pointing tasks: removes the rotation about the tool axis z (unit, base frame) from the angular
  // rows of a Jacobian; the pointing error is then z x z_target.
  static void drop_rotation_about(const Eigen::Vector3d& z, Matrix6Xd& jacobian);
  // The same with the projected rows evaluated in angular_rows (no allocation once it has its size).
  static void drop_rotation_about(const Eigen::Vector3d& z, Matrix6Xd& jacobian, Eigen::Matrix3Xd& angular_rows);

  // Rotation vector (axis * angle, base frame) that turns `from` into `to`.
  static Eigen::Vector3d rotation_error(const Eigen::Matrix3d& to, const Eigen::Matrix3d& from);

 private:
  // Throws isc3::Error naming `who` unless frames holds one frame per segment (a forward pass's).
  void check_frames(const std::vector<Eigen::Isometry3d>& frames, const char* who) const;
  int dof_ = 0;
  std::vector<const JointModel*> joints_;
  std::vector<Eigen::Isometry3d> joint_in_previous_;  // joint i frame (q = 0) in segment i-1's frame (base for i = 0)
  std::vector<Eigen::Vector3d> axes_;                 // joint axes in their own frames
  Eigen::Isometry3d tool_in_last_ = Eigen::Isometry3d::Identity();
  std::vector<SegmentInertia> segments_;
  std::vector<int> link_segment_;
  std::vector<Eigen::Isometry3d> link_in_segment_;
};

}  // namespace isc3
