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
  std::vector<double> noise_sigma_mm;    // the channel noise's std per axis (mm), per slot or one; may be empty
  int64_t warmup_slots = 0;              // the first slots are warm-up: S_e counts the slots after them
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
  // The writing seen from straight above (orthographic, one scale), a height x height square to the right
  // of the arm view: the pen's and the hand's paths over the last top_trail_s seconds flattened onto the
  // x-y plane of Panda space, the transmitted samples, a circle of the channel noise's std around the pen,
  // a grid of top_grid_mm, smaller sent markers, and the labels (scheme, PSNR, time, DC and S_e so far) instead of the arm view's.
  bool top_view = false;
  double top_trail_s = 4.0;
  double top_grid_mm = 10;
  std::function<void(int64_t frame, int64_t frames)> progress;  // called after each frame, may be empty
};

// The scene at one slot (trails up to and including it).
FrameState trajectory_frame(const RobotModel& robot, const SlotSeries& series, int64_t slot,
                            const TrajectoryVideoOptions& options);

// The square of Panda space (x and y, mm) a top view shows.
struct TopViewWindow {
  Eigen::Vector2d centre_mm{0, 0};
  double side_mm = 200;
};
// Frames the pen's paths of the runs: the x-y bounding box of all their pen samples plus a 12.5 % margin
// on each side, at least min_side_mm. Throws on an empty list or an empty series.
TopViewWindow frame_writing(const std::vector<const SlotSeries*>& runs, double min_side_mm = 40);
// The top view's scene at one slot (a size x size picture): window at the bottom, labels above it.
FrameState top_view_frame(const SlotSeries& series, int64_t slot, const TopViewWindow& window, int size_px,
                          const TrajectoryVideoOptions& options);

// One panel of a grid: a run and the scheme shown in its labels (overrides options.scheme when not empty).
struct PanelRun {
  const SlotSeries* series = nullptr;
  std::string scheme;
};
// The grid frame's size: columns x rows panels, each width (+ height with top_view) x height pixels.
Eigen::Vector2i grid_frame_size(size_t panels, int columns, const TrajectoryVideoOptions& options);
// Number of video frames for a series (at least 1).
int64_t trajectory_frame_count(const SlotSeries& series, const TrajectoryVideoOptions& options);
// Renders panels row by row, `columns` per row, all at the same slot (a run shorter than the longest
// holds its last slot) and all top views in one window (frame_writing of every run), to an MP4 (atomic:
// the file appears only when complete). Returns the frames (those of the longest run).
int64_t render_grid_video(const RobotModel& robot, const std::vector<PanelRun>& panels, int columns,
                          const std::string& mp4_path, const TrajectoryVideoOptions& options);
// The grid at one slot as a PNG (atomic).
void render_grid_png(const RobotModel& robot, const std::vector<PanelRun>& panels, int columns, int64_t slot,
                     const std::string& png_path, const TrajectoryVideoOptions& options);
// One run: a grid of one panel.
int64_t render_trajectory_video(const RobotModel& robot, const SlotSeries& series, const std::string& mp4_path,
                                const TrajectoryVideoOptions& options);
void render_trajectory_png(const RobotModel& robot, const SlotSeries& series, int64_t slot,
                           const std::string& png_path, const TrajectoryVideoOptions& options);

}  // namespace isc3
