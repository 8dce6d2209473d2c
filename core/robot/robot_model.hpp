#pragma once
// A robot read from URDF (urdfdom): the kinematic tree, inertials, visual and collision geometry.
// Shared by envs/ (physics, kinematics) and render/ (drawing); neither needs urdfdom itself.
// Frames: every pose is the link frame in the robot base (world) frame, in metres.
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace isc3 {

struct Geometry {
  enum class Type { Mesh, Box, Cylinder, Sphere };
  Type type = Type::Box;
  std::string mesh_path;            // absolute path for Type::Mesh
  Eigen::Vector3d mesh_scale{1, 1, 1};
  Eigen::Vector3d box_size{0, 0, 0};  // full extents (m)
  double radius = 0, length = 0;    // cylinder (along z) and sphere
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // in the link frame
  Eigen::Vector4d rgba{0.9, 0.9, 0.9, 1.0};
};

struct LinkModel {
  std::string name;
  double mass = 0;                                 // kg
  Eigen::Vector3d com = Eigen::Vector3d::Zero();   // in the link frame (m)
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the COM, link-frame axes (kg m^2)
  std::vector<Geometry> visuals, collisions;
  int parent_joint = -1;                           // -1 for the root
};

struct JointModel {
  enum class Type { Revolute, Prismatic, Fixed };
  std::string name;
  Type type = Type::Fixed;
  int parent_link = -1, child_link = -1;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // child frame in the parent frame at q = 0
  Eigen::Vector3d axis{0, 0, 1};                   // in the child frame
  double lower = 0, upper = 0, velocity = 0, effort = 0;  // rad or m, rad/s or m/s, N m or N
  int q_index = -1;                                // index in the movable-joint vector, -1 if fixed
};

class RobotModel {
 public:
  // Parses a URDF file. Mesh filenames ("package://..." or relative) resolve against the URDF's folder,
  // or against mesh_dir_override when given (e.g. a directory of the official Franka meshes).
  // Throws isc3::Error naming the file and what is wrong.
  static RobotModel load_urdf(const std::string& path, const std::string& mesh_dir_override = "");
  static RobotModel from_urdf_string(const std::string& xml, const std::string& base_dir,
                                     const std::string& mesh_dir_override = "");

  std::vector<LinkModel> links;   // topological order: a parent before its children; links[0] is the root
  std::vector<JointModel> joints;
  int num_q() const { return num_q_; }
  int link_index(const std::string& name) const;  // -1 if absent

  // World poses of all links for joint positions q (num_q()).
  std::vector<Eigen::Isometry3d> link_poses(const Eigen::VectorXd& q) const;

  int num_q_ = 0;
};

}  // namespace isc3
