#pragma once
// Videos and frames of one simulated run: the Panda moving, the pen's path (mapped to Panda space) and
// the hand's path as trails, transmitted samples marked, the slots where the receiver predicted shown on
// the hand's trail in the "predicted" style, and a text overlay (scheme, PSNR, duty cycle, error).
// The caller simulates; this file only draws what it is given.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/robot/robot_model.hpp"
#include "render/renderer.hpp"
#include "render/video_writer.hpp"

namespace isc3 {

// Per-slot data of one run. Positions are Panda-space mm (relative to the workspace origin, docs/spec.md §2).
struct SlotSeries {
  std::vector<Eigen::Vector3d> pen_mm;   // x̂_b,i: the sensed pen mapped to Panda space (the target)
  std::vector<Eigen::Vector3d> hand_mm;  // x̄_i: the hand (TCP)
  std::vector<Eigen::VectorXd> q;        // joint positions per slot (robot.num_q()); empty: no robot
  std::vector<uint8_t> sent;             // a_i = 1: the transmitter sent this slot
  std::vector<uint8_t> predicted;        // 1: the receiver used its prediction (no packet arrived)
  std::vector<double> psnr_db;           // per slot, or one value for the whole run
  std::vector<double> error_mm;          // e_i = |x̄_i - x̂_b,i|; may be empty
  size_t size() const { return pen_mm.size(); }
  // Throws isc3::Error naming the first field whose length does not match pen_mm.
  void validate(int num_q) const;
};

struct TrajectoryVideoOptions {
  int width = 640, height = 480;
  double fps = 30;                  // video frames per second; frame k shows slot floor(k slot_hz / fps)
  double slot_hz = 120;             // the slot rate of the data (Config::time.slot_hz)
  double trail_s = 2.0;             // trail length behind the current slot (s); <= 0: the whole history
  Eigen::Vector3d workspace_origin_m{0.45, 0.0, 0.10};
  std::string scheme;               // shown in the overlay when not empty
  bool overlay = true;
  RenderOptions render;             // workspace box, colours, anti-aliasing
  VideoOptions video;               // ffmpeg, preset, quality
  Camera camera = Camera::default_view();
  std::function<void(int64_t frame, int64_t frames)> progress;  // called after each frame, may be empty
};

// The scene at one slot (trails up to and including it).
FrameState trajectory_frame(const RobotModel& robot, const SlotSeries& series, int64_t slot,
                            const TrajectoryVideoOptions& options);
// Number of video frames for a series (at least 1).
int64_t trajectory_frame_count(const SlotSeries& series, const TrajectoryVideoOptions& options);
// Renders the whole series to an MP4 (atomic: the file appears only when complete). Returns the frames.
int64_t render_trajectory_video(const RobotModel& robot, const SlotSeries& series, const std::string& mp4_path,
                                const TrajectoryVideoOptions& options);
// Renders one slot to a PNG (atomic).
void render_trajectory_png(const RobotModel& robot, const SlotSeries& series, int64_t slot,
                           const std::string& png_path, const TrajectoryVideoOptions& options);

}  // namespace isc3
