// Turns per-slot series into frame states and drives the renderer and the video writer.
#include "render/trajectory_video.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.hpp"

namespace isc3 {

namespace {

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

void check_size(size_t got, size_t want, const char* field, bool may_be_empty, bool may_be_one = false) {
  if (got == want || (may_be_empty && got == 0) || (may_be_one && got == 1)) return;
  throw Error(std::string("render: slot series field '") + field + "' has " + std::to_string(got) +
              " entries, pen_mm has " + std::to_string(want));
}

}  // namespace

void SlotSeries::validate(int num_q) const {
  const size_t n = pen_mm.size();
  if (n == 0) throw Error("render: slot series is empty (pen_mm has no entries)");
  check_size(hand_mm.size(), n, "hand_mm", false);
  check_size(q.size(), n, "q", true);
  check_size(sent.size(), n, "sent", true);
  check_size(predicted.size(), n, "predicted", true);
  check_size(psnr_db.size(), n, "psnr_db", true, true);
  check_size(error_mm.size(), n, "error_mm", true);
  for (size_t i = 0; i < q.size(); ++i)
    if (q[i].size() != num_q)
      throw Error("render: slot series q[" + std::to_string(i) + "] has " + std::to_string(q[i].size()) +
                  " joints, the robot has " + std::to_string(num_q));
}

FrameState trajectory_frame(const RobotModel& robot, const SlotSeries& series, int64_t slot,
                            const TrajectoryVideoOptions& options) {
  const int64_t n = int64_t(series.size());
  if (slot < 0 || slot >= n) throw Error("render: slot " + std::to_string(slot) + " outside 0.." + std::to_string(n - 1));
  FrameState s;
  s.camera = options.camera;
  if (!series.q.empty()) s.link_poses = robot.link_poses(series.q[size_t(slot)]);
  const int64_t window = options.trail_s > 0 ? std::max<int64_t>(1, std::llround(options.trail_s * options.slot_hz)) : n;
  const int64_t first = std::max<int64_t>(0, slot - window + 1);
  auto to_base = [&](const Eigen::Vector3d& mm) -> Eigen::Vector3d { return options.workspace_origin_m + mm * 1e-3; };
  for (int64_t i = first; i <= slot; ++i) {
    const Eigen::Vector3d pen = to_base(series.pen_mm[size_t(i)]);
    s.pen_trail.points_m.push_back(pen);
    s.hand_trail.points_m.push_back(to_base(series.hand_mm[size_t(i)]));
    if (!series.predicted.empty()) s.hand_trail.predicted.push_back(series.predicted[size_t(i)]);
    if (!series.sent.empty() && series.sent[size_t(i)]) s.sent_markers_m.push_back(pen);
  }
  if (options.overlay) {
    std::string head = options.scheme.empty() ? "" : "scheme " + options.scheme + "   ";
    if (!series.psnr_db.empty()) head += "PSNR " + fixed(series.psnr_db[series.psnr_db.size() == 1 ? 0 : size_t(slot)], 1) + " dB   ";
    head += "t " + fixed(double(slot) / options.slot_hz, 2) + " s";
    s.overlay_lines.push_back(head);
    std::string stats;
    if (!series.sent.empty()) {
      int64_t sent = 0;
      for (int64_t i = 0; i <= slot; ++i) sent += series.sent[size_t(i)] != 0;
      stats += "DC " + fixed(double(sent) / double(slot + 1), 3) + "   ";
    }
    if (!series.error_mm.empty()) {
      double sum = 0;
      for (int64_t i = 0; i <= slot; ++i) sum += series.error_mm[size_t(i)];
      stats += "error " + fixed(series.error_mm[size_t(slot)], 2) + " mm (mean " + fixed(sum / double(slot + 1), 2) + ")";
    }
    if (!stats.empty()) s.overlay_lines.push_back(stats);
  }
  return s;
}

int64_t trajectory_frame_count(const SlotSeries& series, const TrajectoryVideoOptions& options) {
  if (!(options.fps > 0) || !(options.slot_hz > 0)) throw Error("render: fps and slot_hz must be > 0");
  const double duration_s = double(series.size()) / options.slot_hz;
  return std::max<int64_t>(1, int64_t(std::floor(duration_s * options.fps + 1e-9)));
}

int64_t render_trajectory_video(const RobotModel& robot, const SlotSeries& series, const std::string& mp4_path,
                                const TrajectoryVideoOptions& options) {
  series.validate(robot.num_q());
  const int64_t frames = trajectory_frame_count(series, options);
  Renderer renderer(options.width, options.height, options.render);
  renderer.set_robot(robot);
  VideoWriter video(mp4_path, options.width, options.height, options.fps, options.video);
  for (int64_t k = 0; k < frames; ++k) {
    const int64_t slot = std::min<int64_t>(int64_t(series.size()) - 1, int64_t(std::floor(double(k) * options.slot_hz / options.fps + 1e-9)));
    renderer.draw(trajectory_frame(robot, series, slot, options));
    video.add_frame_rgba(renderer.rgba_bottom_up());
    if (options.progress) options.progress(k + 1, frames);
  }
  video.finish();
  return frames;
}

void render_trajectory_png(const RobotModel& robot, const SlotSeries& series, int64_t slot, const std::string& png_path,
                           const TrajectoryVideoOptions& options) {
  series.validate(robot.num_q());
  Renderer renderer(options.width, options.height, options.render);
  renderer.set_robot(robot);
  renderer.draw(trajectory_frame(robot, series, slot, options));
  renderer.save_png(png_path);
}

}  // namespace isc3
