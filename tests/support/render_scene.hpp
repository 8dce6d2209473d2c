#pragma once
// What the render tests and bench_render share: where test images and videos go, and the moving Panda
// scene they draw (a smooth joint-space motion around the ready pose, 2 s of pen and hand trails, the
// transmitted markers and a two-line overlay).
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/robot/robot_model.hpp"
#include "render/renderer.hpp"

namespace isc3::test_support {

// $ISC3_RENDER_TEST_OUT (to keep the files and look at them), else a folder in the temporary directory.
inline std::string render_test_out_dir() {
  const char* env = std::getenv("ISC3_RENDER_TEST_OUT");
  const std::filesystem::path dir = env && *env ? std::filesystem::path(env) : std::filesystem::temp_directory_path() / "isc3_test_render";
  std::filesystem::create_directories(dir);
  return dir.string();
}

// The joints at a frame of 30 fps: hand above the workspace, pointing down, moving smoothly.
inline Eigen::VectorXd moving_panda_pose(int frame) {
  const double t = frame / 30.0;
  Eigen::VectorXd q(7);
  q << 0.4 * std::sin(0.7 * t), -0.5 + 0.25 * std::sin(0.9 * t), 0.2 * std::sin(0.5 * t),
      -2.2 + 0.3 * std::sin(1.1 * t), 0.1 * std::sin(0.6 * t), 1.75 + 0.2 * std::sin(0.8 * t), 0.785;
  return q;
}

// The scene at a frame: the pose above and 240 slots (2 s at 120 Hz) of trails, every 5th slot sent.
inline FrameState moving_panda_frame(const RobotModel& robot, int frame) {
  FrameState s;
  s.link_poses = robot.link_poses(moving_panda_pose(frame));
  const int trail_slots = 240;
  for (int i = 0; i < trail_slots; ++i) {
    const double t = (frame * 4 + i) / 120.0;
    const Eigen::Vector3d pen(0.45 + 0.15 * std::cos(t), 0.15 * std::sin(1.3 * t), 0.25 + 0.1 * std::sin(0.7 * t));
    s.pen_trail.points_m.push_back(pen);
    s.hand_trail.points_m.push_back(pen + Eigen::Vector3d(0.004 * std::sin(9 * t), 0.004, -0.003));
    const bool sent = (i % 5) == 0;
    s.hand_trail.predicted.push_back(sent ? 0 : (i / 20) % 3 == 2);
    if (sent) s.sent_markers_m.push_back(pen);
  }
  s.overlay_lines = {"scheme isc3   PSNR 30.0 dB", "DC 0.21   error 2.84 mm   slot " + std::to_string(frame * 4)};
  return s;
}

}  // namespace isc3::test_support
