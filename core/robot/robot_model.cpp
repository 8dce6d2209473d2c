// RobotModel: URDF (urdfdom) -> plain Eigen structs. urdfdom stays inside this file.
#include "core/robot/robot_model.hpp"

#include <cmath>
#include <deque>
#include <filesystem>
#include <limits>
#include <map>

#include <urdf_parser/urdf_parser.h>

#include "core/error.hpp"
#include "core/fsutil.hpp"

namespace isc3 {
namespace {

namespace fs = std::filesystem;

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  double qx, qy, qz, qw;
  pose.rotation.getQuaternion(qx, qy, qz, qw);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return t;
}

// "package://pkg/rest" -> "rest"; "file:///abs" -> "/abs"; anything else unchanged.
std::string strip_uri(const std::string& filename) {
  const std::string package = "package://", file = "file://";
  if (filename.rfind(package, 0) == 0) {
    const auto slash = filename.find('/', package.size());
    return slash == std::string::npos ? std::string() : filename.substr(slash + 1);
  }
  if (filename.rfind(file, 0) == 0) return filename.substr(file.size());
  return filename;
}

// A mesh reference resolved against the URDF folder, or swapped for a file of mesh_dir_override.
// Override lookup: the part of the path after "meshes/" (e.g. "visual/link1.obj"), then the same stem
// with the other mesh extensions, then the bare file name: so a directory laid out like
// franka_description's (visual/link1.dae, collision/link1.stl) replaces the project's OBJ files.
std::string resolve_mesh(const std::string& filename, const std::string& base_dir,
                         const std::string& mesh_dir_override, const std::string& where) {
  const std::string rel = strip_uri(filename);
  if (rel.empty()) throw Error(where + ": mesh filename '" + filename + "' has no path after the package name");
  if (mesh_dir_override.empty()) {
    fs::path p(rel);
    if (p.is_relative()) p = fs::path(base_dir) / p;
    p = p.lexically_normal();
    if (!fs::exists(p)) throw Error(where + ": mesh file '" + p.string() + "' does not exist");
    return p.string();
  }
  std::string tail = rel;
  const auto meshes = rel.rfind("meshes/");
  if (meshes != std::string::npos) tail = rel.substr(meshes + 7);
  std::vector<fs::path> tails = {fs::path(tail)};
  if (fs::path(tail).has_parent_path()) tails.push_back(fs::path(tail).filename());
  std::vector<std::string> tried;
  for (const auto& t : tails) {
    for (const char* ext : {"", ".dae", ".stl", ".STL", ".obj"}) {
      fs::path p = fs::path(mesh_dir_override) / t;
      if (*ext) p.replace_extension(ext);
      tried.push_back(p.string());
      if (fs::exists(p)) return p.lexically_normal().string();
    }
  }
  throw Error(where + ": mesh directory '" + mesh_dir_override + "' has no file for '" + filename +
              "' (tried " + tried.front() + " and " + std::to_string(tried.size() - 1) + " variants)");
}

Geometry convert_geometry(const urdf::GeometrySharedPtr& g, const urdf::Pose& origin, const std::string& base_dir,
                          const std::string& mesh_dir_override, const std::string& where) {
  if (!g) throw Error(where + ": element without a geometry (an unsupported shape such as <capsule>?)");
  Geometry out;
  out.origin = to_isometry(origin);
  switch (g->type) {
    case urdf::Geometry::SPHERE: {
      out.type = Geometry::Type::Sphere;
      out.radius = static_cast<const urdf::Sphere&>(*g).radius;
      break;
    }
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(*g);
      out.type = Geometry::Type::Box;
      out.box_size = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(*g);
      out.type = Geometry::Type::Cylinder;
      out.radius = c.radius;
      out.length = c.length;
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(*g);
      out.type = Geometry::Type::Mesh;
      out.mesh_path = resolve_mesh(m.filename, base_dir, mesh_dir_override, where);
      out.mesh_scale = Eigen::Vector3d(m.scale.x, m.scale.y, m.scale.z);
      break;
    }
  }
  return out;
}

}  // namespace

RobotModel RobotModel::load_urdf(const std::string& path, const std::string& mesh_dir_override) {
  std::string xml;
  try {
    xml = read_file(path, size_t(64) << 20);
  } catch (const std::exception& e) {
    throw Error("RobotModel: cannot read URDF '" + path + "': " + e.what());
  }
  const std::string base_dir = fs::absolute(fs::path(path)).parent_path().string();
  try {
    return from_urdf_string(xml, base_dir, mesh_dir_override);
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  }
}

RobotModel RobotModel::from_urdf_string(const std::string& xml, const std::string& base_dir,
                                        const std::string& mesh_dir_override) {
  if (!mesh_dir_override.empty() && !fs::is_directory(mesh_dir_override))
    throw Error("RobotModel: mesh directory '" + mesh_dir_override + "' is not a directory");
  const urdf::ModelInterfaceSharedPtr urdf_model = urdf::parseURDF(xml);
  if (!urdf_model) throw Error("RobotModel: urdfdom rejected the URDF (its console message says where)");
  const urdf::LinkConstSharedPtr root = urdf_model->getRoot();
  if (!root) throw Error("RobotModel: the URDF has no root link");

  RobotModel model;
  // Breadth-first from the root: parents come before children, and each non-root link k is the child of
  // joint k-1, so joints are in topological order too.
  std::deque<std::pair<urdf::LinkConstSharedPtr, int>> queue{{root, -1}};
  while (!queue.empty()) {
    auto [link, parent_index] = queue.front();
    queue.pop_front();
    const int index = static_cast<int>(model.links.size());
    const std::string where = "link '" + link->name + "'";
    LinkModel lm;
    lm.name = link->name;
    if (link->inertial) {
      const auto& in = *link->inertial;
      if (!(in.mass >= 0) || !std::isfinite(in.mass)) throw Error(where + ": mass " + std::to_string(in.mass) + " is not >= 0");
      lm.mass = in.mass;
      const Eigen::Isometry3d frame = to_isometry(in.origin);
      lm.com = frame.translation();
      Eigen::Matrix3d inertia;
      inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      // URDF gives the tensor in the inertial frame; the contract wants link-frame axes.
      lm.inertia = frame.linear() * inertia * frame.linear().transpose();
    }
    for (size_t i = 0; i < link->visual_array.size(); ++i) {
      const auto& v = link->visual_array[i];
      Geometry g = convert_geometry(v->geometry, v->origin, base_dir, mesh_dir_override,
                                    where + " visual " + std::to_string(i));
      if (v->material) g.rgba = Eigen::Vector4d(v->material->color.r, v->material->color.g, v->material->color.b,
                                                v->material->color.a);
      lm.visuals.push_back(std::move(g));
    }
    for (size_t i = 0; i < link->collision_array.size(); ++i) {
      const auto& c = link->collision_array[i];
      lm.collisions.push_back(convert_geometry(c->geometry, c->origin, base_dir, mesh_dir_override,
                                               where + " collision " + std::to_string(i)));
    }
    if (parent_index >= 0) {
      const urdf::Joint& uj = *link->parent_joint;
      const std::string jwhere = "joint '" + uj.name + "'";
      JointModel jm;
      jm.name = uj.name;
      jm.parent_link = parent_index;
      jm.child_link = index;
      jm.origin = to_isometry(uj.parent_to_joint_origin_transform);
      jm.axis = Eigen::Vector3d(uj.axis.x, uj.axis.y, uj.axis.z);
      switch (uj.type) {
        case urdf::Joint::REVOLUTE:
        case urdf::Joint::CONTINUOUS:
          jm.type = JointModel::Type::Revolute;
          break;
        case urdf::Joint::PRISMATIC:
          jm.type = JointModel::Type::Prismatic;
          break;
        case urdf::Joint::FIXED:
          jm.type = JointModel::Type::Fixed;
          break;
        default:
          throw Error(jwhere + ": only revolute, continuous, prismatic and fixed joints are supported");
      }
      if (jm.type != JointModel::Type::Fixed) {
        if (jm.axis.norm() < 1e-9) throw Error(jwhere + ": axis is zero");
        jm.axis.normalize();
        if (uj.type == urdf::Joint::CONTINUOUS) {
          jm.lower = -std::numeric_limits<double>::infinity();
          jm.upper = std::numeric_limits<double>::infinity();
        }
        if (uj.limits) {
          if (uj.type != urdf::Joint::CONTINUOUS) {
            jm.lower = uj.limits->lower;
            jm.upper = uj.limits->upper;
          }
          jm.velocity = uj.limits->velocity;
          jm.effort = uj.limits->effort;
        } else if (uj.type != urdf::Joint::CONTINUOUS) {
          throw Error(jwhere + ": a " + std::string(jm.type == JointModel::Type::Revolute ? "revolute" : "prismatic") +
                      " joint needs <limit>");
        }
        if (!(jm.lower <= jm.upper)) throw Error(jwhere + ": limit lower > upper");
        if (!(jm.velocity >= 0) || !(jm.effort >= 0)) throw Error(jwhere + ": velocity and effort limits must be >= 0");
        jm.q_index = model.num_q_++;
      }
      lm.parent_joint = static_cast<int>(model.joints.size());
      model.joints.push_back(jm);
    }
    model.links.push_back(std::move(lm));
    for (const auto& child : link->child_links) queue.emplace_back(child, index);
  }
  return model;
}

int RobotModel::link_index(const std::string& name) const {
  for (size_t i = 0; i < links.size(); ++i)
    if (links[i].name == name) return static_cast<int>(i);
  return -1;
}

std::vector<Eigen::Isometry3d> RobotModel::link_poses(const Eigen::VectorXd& q) const {
  if (q.size() != num_q_)
    throw Error("RobotModel::link_poses: q has " + std::to_string(q.size()) + " entries, the model has " +
                std::to_string(num_q_) + " movable joints");
  std::vector<Eigen::Isometry3d> poses(links.size(), Eigen::Isometry3d::Identity());
  for (const JointModel& j : joints) {
    Eigen::Isometry3d t = poses[j.parent_link] * j.origin;
    if (j.type == JointModel::Type::Revolute) {
      t.rotate(Eigen::AngleAxisd(q[j.q_index], j.axis));
    } else if (j.type == JointModel::Type::Prismatic) {
      t.translate(j.axis * q[j.q_index]);
    }
    poses[j.child_link] = t;
  }
  return poses;
}

}  // namespace isc3
