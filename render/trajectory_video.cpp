// Turns per-slot series into frame states and drives the renderer and the video writer.
#include "render/trajectory_video.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "core/error.hpp"
#include "render/image_io.hpp"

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
  check_size(noise_sigma_mm.size(), n, "noise_sigma_mm", true, true);
  if (warmup_slots < 0) throw Error("render: slot series warmup_slots is " + std::to_string(warmup_slots) + ", expected >= 0");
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
  if (options.overlay && !options.top_view) {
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

TopViewWindow frame_writing(const std::vector<const SlotSeries*>& runs, double min_side_mm) {
  if (runs.empty()) throw Error("render: no runs to frame");
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  for (const SlotSeries* r : runs) {
    if (!r || r->pen_mm.empty()) throw Error("render: a run to frame is empty");
    for (const auto& p : r->pen_mm) {
      lo = lo.cwiseMin(p.head<2>());
      hi = hi.cwiseMax(p.head<2>());
    }
  }
  TopViewWindow w;
  w.centre_mm = 0.5 * (lo + hi);
  w.side_mm = std::max(min_side_mm, 1.25 * (hi - lo).maxCoeff());
  return w;
}

FrameState top_view_frame(const SlotSeries& series, int64_t slot, const TopViewWindow& window, int size_px,
                          const TrajectoryVideoOptions& options) {
  const int64_t n = int64_t(series.size());
  if (slot < 0 || slot >= n) throw Error("render: slot " + std::to_string(slot) + " outside 0.." + std::to_string(n - 1));
  if (size_px < 16) throw Error("render: top view of " + std::to_string(size_px) + " pixels, expected >= 16");
  if (!(window.side_mm > 0)) throw Error("render: top view window side must be > 0 mm");
  FrameState s;
  // The labels take the top band (three lines of text); the window fills the square below it.
  const double cap_px = options.render.text_cap_px > 0 ? options.render.text_cap_px : std::max(8.0, 14.0 * size_px / 480.0);
  const double band = std::min(0.4, 5.9 * cap_px / size_px);
  const double height_m = window.side_mm * 1e-3 / (1 - band);
  const Eigen::Vector3d centre = options.workspace_origin_m + Eigen::Vector3d(window.centre_mm.x(), window.centre_mm.y(), 0) * 1e-3;
  const Eigen::Vector3d target(centre.x(), centre.y() + 0.5 * band * height_m, 0);
  s.camera.eye_m = target + Eigen::Vector3d(0, 0, 2.0);
  s.camera.target_m = target;
  s.camera.up = Eigen::Vector3d::UnitY();  // x to the right, y up: the page as the plots draw it
  s.camera.ortho_height_m = height_m;
  s.camera.near_m = 0.5;
  s.camera.far_m = 4.0;

  const int64_t window_slots = options.top_trail_s > 0 ? std::max<int64_t>(1, std::llround(options.top_trail_s * options.slot_hz)) : n;
  const int64_t first = std::max<int64_t>(0, slot - window_slots + 1);
  // Flattened onto the floor: the pen above the hand, so that the order of drawing decides.
  auto flat = [&](const Eigen::Vector3d& mm, double z_m) -> Eigen::Vector3d {
    return Eigen::Vector3d(options.workspace_origin_m.x() + mm.x() * 1e-3, options.workspace_origin_m.y() + mm.y() * 1e-3, z_m);
  };
  for (int64_t i = first; i <= slot; ++i) {
    const Eigen::Vector3d pen = flat(series.pen_mm[size_t(i)], 0.003);
    s.pen_trail.points_m.push_back(pen);
    s.hand_trail.points_m.push_back(flat(series.hand_mm[size_t(i)], 0.002));
    if (!series.predicted.empty()) s.hand_trail.predicted.push_back(series.predicted[size_t(i)]);
    if (!series.sent.empty() && series.sent[size_t(i)]) s.sent_markers_m.push_back(pen);
  }
  double sigma_mm = 0;
  if (!series.noise_sigma_mm.empty()) {
    sigma_mm = series.noise_sigma_mm[series.noise_sigma_mm.size() == 1 ? 0 : size_t(slot)];
    const Eigen::Vector3d c = flat(series.pen_mm[size_t(slot)], 0.004);
    constexpr int kSegments = 72;
    for (int k = 0; k < kSegments; ++k) {
      const double a0 = 2 * M_PI * k / kSegments, a1 = 2 * M_PI * (k + 1) / kSegments;
      s.guide_segments_m.push_back(c + 1e-3 * sigma_mm * Eigen::Vector3d(std::cos(a0), std::sin(a0), 0));
      s.guide_segments_m.push_back(c + 1e-3 * sigma_mm * Eigen::Vector3d(std::cos(a1), std::sin(a1), 0));
    }
  }
  if (options.overlay) {
    std::string head = options.scheme.empty() ? "" : options.scheme + "   ";
    if (!series.psnr_db.empty()) head += fixed(series.psnr_db[series.psnr_db.size() == 1 ? 0 : size_t(slot)], 0) + " dB   ";
    s.overlay_lines.push_back(head + "t " + fixed(double(slot) / options.slot_hz, 1) + " s");
    std::string stats;
    if (!series.sent.empty()) {
      int64_t sent = 0;
      for (int64_t i = 0; i <= slot; ++i) sent += series.sent[size_t(i)] != 0;
      stats += "DC " + fixed(double(sent) / double(slot + 1), 2) + "   ";
    }
    if (!series.error_mm.empty()) {
      double sum = 0;
      for (int64_t i = series.warmup_slots; i <= slot; ++i) sum += series.error_mm[size_t(i)];
      stats += slot < series.warmup_slots ? "S_e (warm-up)" : "S_e " + fixed(sum / double(slot + 1 - series.warmup_slots), 1) + " mm";
    }
    if (!stats.empty()) s.overlay_lines.push_back(stats);
    std::string key = "grid " + fixed(options.top_grid_mm, 0) + " mm";
    if (!series.noise_sigma_mm.empty()) key = "sigma " + fixed(sigma_mm, sigma_mm < 10 ? 1 : 0) + " mm: circle, " + key;
    s.overlay_lines.push_back(key);
  }
  return s;
}

Eigen::Vector2i grid_frame_size(size_t panels, int columns, const TrajectoryVideoOptions& options) {
  if (panels == 0) throw Error("render: a grid needs at least one panel");
  if (columns < 1) throw Error("render: a grid needs at least one column, got " + std::to_string(columns));
  const int cols = std::min<int>(columns, int(panels));
  const int rows = int((panels + size_t(cols) - 1) / size_t(cols));
  const int panel_w = options.width + (options.top_view ? options.height : 0);
  return {cols * panel_w, rows * options.height};
}

int64_t trajectory_frame_count(const SlotSeries& series, const TrajectoryVideoOptions& options) {
  if (!(options.fps > 0) || !(options.slot_hz > 0)) throw Error("render: fps and slot_hz must be > 0");
  const double duration_s = double(series.size()) / options.slot_hz;
  return std::max<int64_t>(1, int64_t(std::floor(duration_s * options.fps + 1e-9)));
}

namespace {

// Draws grid frames: one renderer for the arm views, one for the top views, panels copied into one
// bottom-up RGBA picture (the renderers' and the video writer's row order), a dark line between panels.
class GridPainter {
 public:
  GridPainter(const RobotModel& robot, const std::vector<PanelRun>& panels, int columns, const TrajectoryVideoOptions& options)
      : robot_(robot), panels_(panels), options_(options), size_(grid_frame_size(panels.size(), columns, options)),
        columns_(std::min<int>(columns, int(panels.size()))), arm_(options.width, options.height, options.render) {
    std::vector<const SlotSeries*> runs;
    for (const PanelRun& p : panels) {
      if (!p.series) throw Error("render: a panel has no series");
      p.series->validate(robot.num_q());
      runs.push_back(p.series);
      longest_ = std::max(longest_, p.series->size());
    }
    arm_.set_robot(robot);
    if (options.top_view) {
      window_ = frame_writing(runs);
      RenderOptions t = options.render;
      t.draw_floor = false;
      t.draw_workspace = false;
      t.grid_step_m = options.top_grid_mm * 1e-3;
      t.grid_half_extent_m = std::ceil(2.0 / t.grid_step_m) * t.grid_step_m;  // 2 m or more: the whole window
      t.background = {1.0f, 1.0f, 1.0f};
      t.marker_px = std::min(t.marker_px, 3.0f);  // dense sent samples must not hide the pen's path
      t.blend_hidden_trails = false;              // nothing hides a path here: the pen stays above the hand
      top_ = std::make_unique<Renderer>(options.height, options.height, t);
    }
    pixels_.assign(size_t(size_.x()) * size_.y() * 4, 0);
  }
  Eigen::Vector2i size() const { return size_; }
  size_t longest() const { return longest_; }

  const std::vector<uint8_t>& draw(int64_t slot) {
    const int h = options_.height, panel_w = size_.x() / columns_, rows = size_.y() / h;
    for (size_t k = 0; k < panels_.size(); ++k) {
      const SlotSeries& series = *panels_[k].series;
      TrajectoryVideoOptions o = options_;
      if (!panels_[k].scheme.empty()) o.scheme = panels_[k].scheme;
      const int64_t at = std::min<int64_t>(slot, int64_t(series.size()) - 1);
      const int x0 = int(k % size_t(columns_)) * panel_w, row_bu = rows - 1 - int(k / size_t(columns_));
      arm_.draw(trajectory_frame(robot_, series, at, o));
      copy(arm_, x0, row_bu * h);
      if (top_) {
        top_->draw(top_view_frame(series, at, window_, h, o));
        copy(*top_, x0 + o.width, row_bu * h);
      }
    }
    // Separators: the top and left edge of every panel but the first row's and column's.
    for (int c = 1; c < columns_; ++c)
      for (int y = 0; y < size_.y(); ++y) dark(c * panel_w, y), dark(c * panel_w - 1, y);
    for (int r = 1; r < rows; ++r)
      for (int x = 0; x < size_.x(); ++x) dark(x, r * h), dark(x, r * h - 1);
    return pixels_;
  }

 private:
  void copy(const Renderer& r, int x0, int y0_bu) {
    const uint8_t* src = r.rgba_bottom_up();
    for (int y = 0; y < r.height(); ++y)
      std::copy_n(src + size_t(y) * r.width() * 4, size_t(r.width()) * 4, pixels_.data() + (size_t(y0_bu + y) * size_.x() + x0) * 4);
  }
  void dark(int x, int y_bu) {
    uint8_t* p = pixels_.data() + (size_t(y_bu) * size_.x() + x) * 4;
    p[0] = p[1] = p[2] = 40;
    p[3] = 255;
  }

  const RobotModel& robot_;
  const std::vector<PanelRun>& panels_;
  const TrajectoryVideoOptions& options_;
  Eigen::Vector2i size_;
  int columns_;
  size_t longest_ = 0;
  Renderer arm_;
  std::unique_ptr<Renderer> top_;
  TopViewWindow window_;
  std::vector<uint8_t> pixels_;
};

}  // namespace

int64_t render_grid_video(const RobotModel& robot, const std::vector<PanelRun>& panels, int columns,
                          const std::string& mp4_path, const TrajectoryVideoOptions& options) {
  GridPainter painter(robot, panels, columns, options);
  SlotSeries longest;
  longest.pen_mm.resize(painter.longest());
  const int64_t frames = trajectory_frame_count(longest, options);
  VideoWriter video(mp4_path, painter.size().x(), painter.size().y(), options.fps, options.video);
  for (int64_t k = 0; k < frames; ++k) {
    const int64_t slot = std::min<int64_t>(int64_t(painter.longest()) - 1, int64_t(std::floor(double(k) * options.slot_hz / options.fps + 1e-9)));
    video.add_frame_rgba(painter.draw(slot).data());
    if (options.progress) options.progress(k + 1, frames);
  }
  video.finish();
  return frames;
}

void render_grid_png(const RobotModel& robot, const std::vector<PanelRun>& panels, int columns, int64_t slot,
                     const std::string& png_path, const TrajectoryVideoOptions& options) {
  GridPainter painter(robot, panels, columns, options);
  if (slot < 0 || slot >= int64_t(painter.longest()))
    throw Error("render: slot " + std::to_string(slot) + " outside 0.." + std::to_string(int64_t(painter.longest()) - 1));
  const std::vector<uint8_t>& rgba = painter.draw(slot);
  const int w = painter.size().x(), h = painter.size().y();
  std::vector<uint8_t> rgb(size_t(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) rgb[(size_t(y) * w + x) * 3 + c] = rgba[(size_t(h - 1 - y) * w + x) * 4 + c];
  write_png_rgb(png_path, w, h, rgb.data());
}

int64_t render_trajectory_video(const RobotModel& robot, const SlotSeries& series, const std::string& mp4_path,
                                const TrajectoryVideoOptions& options) {
  return render_grid_video(robot, {PanelRun{&series, ""}}, 1, mp4_path, options);
}

void render_trajectory_png(const RobotModel& robot, const SlotSeries& series, int64_t slot, const std::string& png_path,
                           const TrajectoryVideoOptions& options) {
  render_grid_png(robot, {PanelRun{&series, ""}}, 1, slot, png_path, options);
}

}  // namespace isc3
