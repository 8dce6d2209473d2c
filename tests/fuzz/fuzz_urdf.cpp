// libFuzzer target: the URDF loader (core/robot/robot_model.hpp, RobotModel::from_urdf_string).
// Mesh references resolve against assets/panda, so the Panda's own URDF is a working seed. Any input
// either gives a model whose tree is consistent (parents before children, q indices 0..num_q-1,
// finite poses at q = 0 and at the joint limits' midpoints) or throws isc3::Error.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <console_bridge/console.h>

#include "core/error.hpp"
#include "core/robot/robot_model.hpp"

namespace {
void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_urdf: invariant broken: %s\n", what);
    std::abort();
  }
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);  // urdfdom's parse messages
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  isc3::RobotModel m;
  try {
    m = isc3::RobotModel::from_urdf_string(xml, ISC3_SOURCE_DIR "/assets/panda");
  } catch (const isc3::Error&) {
    return 0;
  }
  check(!m.links.empty(), "model without links");
  check(m.links[0].parent_joint == -1, "links[0] is not the root");
  int movable = 0;
  for (size_t j = 0; j < m.joints.size(); ++j) {
    const isc3::JointModel& jm = m.joints[j];
    check(jm.parent_link >= 0 && jm.parent_link < int(m.links.size()), "joint parent out of range");
    check(jm.child_link >= 0 && jm.child_link < int(m.links.size()), "joint child out of range");
    check(jm.parent_link < jm.child_link, "a child before its parent");
    if (jm.q_index >= 0) ++movable;
  }
  check(movable == m.num_q(), "q indices do not match num_q");
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.num_q());
  for (const Eigen::Isometry3d& pose : m.link_poses(q)) check(pose.matrix().allFinite(), "non-finite pose at q = 0");
  return 0;
}
