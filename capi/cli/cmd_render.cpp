// `isc3 render` drawing half: robot loading, options from the configuration, progress, output kind.
#include "capi/cli/cmd_render.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/progress.hpp"
#include "core/robot/robot_model.hpp"

namespace isc3::cli {

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

void parse_render_size(const std::string& text, RenderArgs& args) {
  int w = 0, h = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 16 || h < 16 || w > 7680 || h > 4320)
    throw Error("--size: expected WxH with 16 <= W <= 7680 and 16 <= H <= 4320 (e.g. 640x480), got '" + text + "'");
  args.width = w;
  args.height = h;
}

int render_slots(const Global& g, const RenderArgs& args, const SlotSeries& slots) {
  return render_panels(g, args, {PanelRun{&slots, ""}}, 1);
}

int render_panels(const Global& g, const RenderArgs& args, const std::vector<PanelRun>& panels, int columns) {
  const bool video = ends_with(args.out, ".mp4");
  if (!video && !ends_with(args.out, ".png")) throw Error("--out: expected a .mp4 or .png file name, got '" + args.out + "'");
  if (video && (args.width % 2 || args.height % 2))
    throw Error("--size: video needs even width and height, got " + std::to_string(args.width) + "x" + std::to_string(args.height));
  if (!(args.fps > 0 && args.fps <= 240)) throw Error("--fps: expected 0 < fps <= 240, got " + std::to_string(args.fps));
  const Config cfg = g.load_config();
  const std::string urdf = assets_dir() + "/panda/panda.urdf";
  const RobotModel robot = RobotModel::load_urdf(urdf, args.meshes_dir);

  TrajectoryVideoOptions o;
  o.width = args.width;
  o.height = args.height;
  o.fps = args.fps;
  o.slot_hz = cfg.time.slot_hz;
  o.trail_s = args.trail_s;
  o.scheme = args.scheme;
  o.workspace_origin_m = Eigen::Vector3d(cfg.spaces.workspace_origin_m[0], cfg.spaces.workspace_origin_m[1], cfg.spaces.workspace_origin_m[2]);
  o.render.workspace_origin_m = o.workspace_origin_m;
  o.render.workspace_lo_mm = Eigen::Vector3d(cfg.spaces.panda_lo_mm[0], cfg.spaces.panda_lo_mm[1], cfg.spaces.panda_lo_mm[2]);
  o.render.workspace_hi_mm = Eigen::Vector3d(cfg.spaces.panda_hi_mm[0], cfg.spaces.panda_hi_mm[1], cfg.spaces.panda_hi_mm[2]);
  o.render.msaa_samples = args.anti_alias ? 4 : 0;
  o.top_view = args.top_view;
  o.top_trail_s = args.top_trail_s;
  const Eigen::Vector2i size = grid_frame_size(panels.size(), columns, o);
  int64_t last = 0;
  for (const PanelRun& p : panels) last = std::max<int64_t>(last, int64_t(p.series->size()) - 1);

  const std::filesystem::path parent = std::filesystem::path(args.out).parent_path();
  if (!parent.empty()) make_dirs(parent.string());
  if (!video) {
    render_grid_png(robot, panels, columns, last, args.out, o);
    std::printf("wrote %s: slot %lld, %dx%d\n", args.out.c_str(), static_cast<long long>(last), size.x(), size.y());
    return 0;
  }
  SlotSeries longest;
  longest.pen_mm.resize(size_t(last + 1));
  Progress progress("render", trajectory_frame_count(longest, o), "frames");
  o.progress = [&](int64_t frame, int64_t) { progress.update(frame); };
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t frames = render_grid_video(robot, panels, columns, args.out, o);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  progress.finish();
  std::printf("wrote %s: %lld frames, %dx%d at %g fps (%.1f s, %.1f ms per frame)\n", args.out.c_str(),
              static_cast<long long>(frames), size.x(), size.y(), args.fps, seconds, 1e3 * seconds / double(frames));
  return 0;
}

}  // namespace isc3::cli
