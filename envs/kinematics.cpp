#include "envs/kinematics.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include "core/error.hpp"

namespace isc3 {

ArmKinematics::ArmKinematics(const RobotModel& model, const std::string& tool_link) {
  const int tool = model.link_index(tool_link);
  if (tool < 0) throw Error("ArmKinematics: the model has no link '" + tool_link + "'");
  // Walk from the tool to the root, collecting the movable joints of the chain.
  for (int link = tool; model.links[link].parent_joint >= 0;) {
    const JointModel& j = model.joints[model.links[link].parent_joint];
    if (j.type != JointModel::Type::Fixed) joints_.push_back(&j);
    link = j.parent_link;
  }
  std::reverse(joints_.begin(), joints_.end());
  dof_ = static_cast<int>(joints_.size());
  if (dof_ != model.num_q())
    throw Error("ArmKinematics: " + std::to_string(model.num_q() - dof_) + " movable joint(s) lie off the path from '" +
                model.links[0].name + "' to '" + tool_link + "' (only serial arms are supported)");
  for (int i = 0; i < dof_; ++i)
    if (joints_[i]->q_index != i) throw Error("ArmKinematics: joint '" + joints_[i]->name + "' is out of chain order");

  // Constant geometry, read off the model at q = 0.
  const std::vector<Eigen::Isometry3d> poses = model.link_poses(Eigen::VectorXd::Zero(dof_));
  std::vector<Eigen::Isometry3d> segment_frame(dof_);
  for (int i = 0; i < dof_; ++i) segment_frame[i] = poses[joints_[i]->child_link];
  for (int i = 0; i < dof_; ++i) {
    const Eigen::Isometry3d previous = i == 0 ? Eigen::Isometry3d::Identity() : segment_frame[i - 1];
    joint_in_previous_.push_back(previous.inverse() * segment_frame[i]);
    axes_.push_back(joints_[i]->axis);
  }
  tool_in_last_ = (dof_ ? segment_frame[dof_ - 1] : Eigen::Isometry3d::Identity()).inverse() * poses[tool];

  // Which segment moves each link, and where the link sits in that segment's frame.
  link_segment_.assign(model.links.size(), -1);
  link_in_segment_.assign(model.links.size(), Eigen::Isometry3d::Identity());
  for (size_t l = 1; l < model.links.size(); ++l) {
    const JointModel& j = model.joints[model.links[l].parent_joint];
    link_segment_[l] = j.type == JointModel::Type::Fixed ? link_segment_[j.parent_link] : j.q_index;
  }
  for (size_t l = 0; l < model.links.size(); ++l) {
    const int s = link_segment_[l];
    link_in_segment_[l] = (s < 0 ? Eigen::Isometry3d::Identity() : segment_frame[s]).inverse() * poses[l];
  }

  // Merge the links of each segment: total mass, common centre of mass, parallel-axis inertia.
  segments_.assign(dof_, SegmentInertia{});
  for (size_t l = 0; l < model.links.size(); ++l) {
    const int s = link_segment_[l];
    if (s < 0 || model.links[l].mass <= 0) continue;
    segments_[s].mass += model.links[l].mass;
    segments_[s].com += model.links[l].mass * (link_in_segment_[l] * model.links[l].com);
  }
  for (auto& seg : segments_)
    if (seg.mass > 0) seg.com /= seg.mass;
  for (size_t l = 0; l < model.links.size(); ++l) {
    const int s = link_segment_[l];
    if (s < 0 || model.links[l].mass <= 0) continue;
    const LinkModel& link = model.links[l];
    const Eigen::Matrix3d r = link_in_segment_[l].linear();
    const Eigen::Vector3d d = link_in_segment_[l] * link.com - segments_[s].com;
    segments_[s].inertia += r * link.inertia * r.transpose() +
                            link.mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  }
  for (int i = 0; i < dof_; ++i)
    if (segments_[i].mass <= 0) throw Error("ArmKinematics: the segment moved by '" + joints_[i]->name + "' has no mass");
}

void ArmKinematics::check_frames(const std::vector<Eigen::Isometry3d>& frames, const char* who) const {
  if (int(frames.size()) != dof_)
    throw Error(std::string(who) + ": " + std::to_string(frames.size()) + " frames, expected " + std::to_string(dof_));
}

Eigen::Isometry3d ArmKinematics::forward(const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>* segment_frames) const {
  if (q.size() != dof_) throw Error("ArmKinematics::forward: q has " + std::to_string(q.size()) + " entries, expected " + std::to_string(dof_));
  if (segment_frames) segment_frames->resize(dof_);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < dof_; ++i) {
    t = t * joint_in_previous_[i];
    if (joints_[i]->type == JointModel::Type::Revolute)
      t.rotate(Eigen::AngleAxisd(q[i], axes_[i]));
    else
      t.translate(axes_[i] * q[i]);
    if (segment_frames) (*segment_frames)[i] = t;
  }
  return t * tool_in_last_;
}

Eigen::Isometry3d ArmKinematics::forward_and_jacobian(const Eigen::VectorXd& q, Matrix6Xd& jacobian) const {
  std::vector<Eigen::Isometry3d> frames;
  return forward_and_jacobian(q, jacobian, frames);
}

Eigen::Isometry3d ArmKinematics::forward_and_jacobian(const Eigen::VectorXd& q, Matrix6Xd& jacobian,
                                                      std::vector<Eigen::Isometry3d>& frames) const {
  const Eigen::Isometry3d tool = forward(q, &frames);
  jacobian.setZero(6, dof_);
  const Eigen::Vector3d p = tool.translation();
  for (int i = 0; i < dof_; ++i) {
    const Eigen::Vector3d z = frames[i].linear() * axes_[i];
    if (joints_[i]->type == JointModel::Type::Revolute) {
      jacobian.col(i) << z.cross(p - frames[i].translation()), z;
    } else {
      jacobian.col(i) << z, Eigen::Vector3d::Zero();
    }
  }
  return tool;
}

Matrix6Xd ArmKinematics::jacobian(const Eigen::VectorXd& q) const {
  Matrix6Xd j;
  forward_and_jacobian(q, j);
  return j;
}

Eigen::VectorXd ArmKinematics::gravity_torque(const Eigen::VectorXd& q, const Eigen::Vector3d& g) const {
  std::vector<Eigen::Isometry3d> frames;
  Eigen::VectorXd tau;
  forward(q, &frames);
  gravity_torque_at(frames, g, tau);
  return tau;
}

void ArmKinematics::gravity_torque_at(const std::vector<Eigen::Isometry3d>& frames, const Eigen::Vector3d& g,
                                      Eigen::VectorXd& tau) const {
  check_frames(frames, "ArmKinematics::gravity_torque_at");
  gravity_torque_of(
      [&](int i, Eigen::Vector3d& com, Eigen::Vector3d& anchor, Eigen::Vector3d& axis) {
        com = frames[i] * segments_[i].com;
        anchor = frames[i].translation();
        axis = frames[i].linear() * axes_[i];
      },
      g, tau);
}

Eigen::MatrixXd ArmKinematics::mass_matrix(const Eigen::VectorXd& q) const {
  std::vector<Eigen::Isometry3d> frames;
  Eigen::MatrixXd m;
  forward(q, &frames);
  mass_matrix_at(frames, m);
  return m;
}

void ArmKinematics::mass_matrix_at(const std::vector<Eigen::Isometry3d>& frames, Eigen::MatrixXd& m) const {
  check_frames(frames, "ArmKinematics::mass_matrix_at");
  // M = sum_k m_k Jv_k^T Jv_k + Jw_k^T I_k,world Jw_k, where joint i <= k moves segment k's centre of
  // mass c_k with column z_i x (c_k - o_i) (revolute) or z_i (prismatic) and turns it with z_i (revolute).
  // Only the entries i, j <= k get a term from segment k; the lower triangle is summed and mirrored.
  constexpr int kMaxDof = 16;  // fixed-capacity scratch: no heap allocation (the drive calls this per slot)
  if (dof_ > kMaxDof) throw Error("ArmKinematics::mass_matrix_at: more than 16 joints");
  // z_i per joint; jw_i = z_i for a revolute joint, 0 for a prismatic one (it turns nothing).
  Eigen::Vector3d z[kMaxDof], jw[kMaxDof], jv[kMaxDof], iw[kMaxDof];
  bool revolute[kMaxDof];
  for (int i = 0; i < dof_; ++i) {
    z[i] = frames[i].linear() * axes_[i];
    revolute[i] = joints_[i]->type == JointModel::Type::Revolute;
    jw[i] = revolute[i] ? z[i] : Eigen::Vector3d::Zero();
  }
  m.setZero(dof_, dof_);
  for (int k = 0; k < dof_; ++k) {
    const Eigen::Vector3d c = frames[k] * segments_[k].com;
    const Eigen::Matrix3d r = frames[k].linear();
    const Eigen::Matrix3d inertia_world = r * segments_[k].inertia * r.transpose();
    const double mass = segments_[k].mass;
    for (int i = 0; i <= k; ++i) {
      jv[i] = revolute[i] ? Eigen::Vector3d(z[i].cross(c - frames[i].translation())) : z[i];
      iw[i] = inertia_world * jw[i];
    }
    for (int i = 0; i <= k; ++i)
      for (int j = 0; j <= i; ++j) m(i, j) += mass * jv[i].dot(jv[j]) + jw[i].dot(iw[j]);
  }
  for (int i = 0; i < dof_; ++i)
    for (int j = 0; j < i; ++j) m(j, i) = m(i, j);
}

Eigen::VectorXd ArmKinematics::damped_least_squares(const Matrix6Xd& jacobian, const Vector6d& twist, double lambda) {
  Eigen::Matrix<double, 6, 6> a = jacobian * jacobian.transpose();
  a.diagonal().array() += lambda * lambda;
  return jacobian.transpose() * a.llt().solve(twist);
}

void ArmKinematics::drop_rotation_about(const Eigen::Vector3d& z, Matrix6Xd& jacobian) {
  Eigen::Matrix3Xd angular_rows;
  drop_rotation_about(z, jacobian, angular_rows);
}

void ArmKinematics::drop_rotation_about(const Eigen::Vector3d& z, Matrix6Xd& jacobian, Eigen::Matrix3Xd& angular_rows) {
  const Eigen::Matrix3d projection = Eigen::Matrix3d::Identity() - z * z.transpose();
  angular_rows.noalias() = projection * jacobian.bottomRows<3>();
  jacobian.bottomRows<3>() = angular_rows;
}

Eigen::Vector3d ArmKinematics::rotation_error(const Eigen::Matrix3d& to, const Eigen::Matrix3d& from) {
  const Eigen::AngleAxisd aa(to * from.transpose());
  return aa.angle() * aa.axis();
}

ArmKinematics::IkResult ArmKinematics::solve_pose(const Eigen::Isometry3d& target, const Eigen::VectorXd& q_start,
                                                  const Eigen::VectorXd& q_posture, double margin_rad,
                                                  int max_iterations, double tolerance_m, bool yaw_free) const {
  IkResult result;
  result.q = q_start;
  Matrix6Xd j;
  for (result.iterations = 0; result.iterations < max_iterations; ++result.iterations) {
    const Eigen::Isometry3d tool = forward_and_jacobian(result.q, j);
    Vector6d error;
    if (yaw_free) {
      const Eigen::Vector3d z = tool.linear().col(2);
      error << target.translation() - tool.translation(), z.cross(target.linear().col(2));
      drop_rotation_about(z, j);
    } else {
      error << target.translation() - tool.translation(), rotation_error(target.linear(), tool.linear());
    }
    result.position_error_m = error.head<3>().norm();
    result.orientation_error_rad = error.tail<3>().norm();
    if (result.position_error_m < tolerance_m && result.orientation_error_rad < tolerance_m) {
      result.converged = true;
      break;
    }
    constexpr double lambda = 0.01;  // damping (m): keeps steps bounded near singularities
    Eigen::Matrix<double, 6, 6> a = j * j.transpose();
    a.diagonal().array() += lambda * lambda;
    const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(a);
    Eigen::VectorXd dq = j.transpose() * llt.solve(error);
    // Null-space pull towards the posture, so the redundant joint settles somewhere sensible. The damped
    // projection leaks a little into the task, so the pull stops once the hand is within 0.1 mm (or after
    // a quarter of the iterations: near a stretched-arm singularity the leak would balance the task).
    const double pull_gain = result.position_error_m > 1e-4 && result.iterations < max_iterations / 4 ? 0.1 : 0.0;
    const Eigen::VectorXd pull = pull_gain * (q_posture - result.q);
    dq += pull - j.transpose() * llt.solve(j * pull);
    const double norm = dq.norm();
    if (norm > 0.2) dq *= 0.2 / norm;
    result.q += dq;
    for (int i = 0; i < dof_; ++i)
      result.q[i] = std::clamp(result.q[i], joints_[i]->lower + margin_rad, joints_[i]->upper - margin_rad);
  }
  return result;
}

}  // namespace isc3
