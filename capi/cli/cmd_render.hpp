#pragma once
// `isc3 render`: draws an already simulated run (per-slot series) as an MP4 video or a PNG frame.
// The caller (the render subcommand, after running the environment on --trajectory with --scheme at
// --psnr) fills the series; this part only loads the Panda and draws.
#include <string>

#include "capi/cli/commands.hpp"
#include "render/trajectory_video.hpp"

namespace isc3::cli {

struct RenderArgs {
  std::string out;          // .mp4: the whole run as a video; .png: the last slot as a picture
  std::string scheme;       // shown in the overlay
  int width = 640, height = 480;  // --size WxH (even numbers for video)
  double fps = 30;          // --fps: video frames per second (the run plays in real time)
  double trail_s = 2.0;     // seconds of trail behind the current slot; <= 0: the whole run
  std::string meshes_dir;   // official Franka meshes (visual/*.dae); empty: the project's meshes
  bool anti_alias = false;  // 4x MSAA: smoother edges, about 2.5x the rendering CPU
  bool top_view = true;     // the writing from above, a height x height square beside each arm view
  double top_trail_s = 4.0; // seconds of the top view's trails
};

// Parses "WxH" (e.g. "1280x720") into args.width/height; throws isc3::Error naming the option.
void parse_render_size(const std::string& text, RenderArgs& args);

// Renders slots to args.out, with the workspace and slot rate of the configuration: the arm view of
// args.width x args.height and, with top_view, the top view beside it. Prints one line ("wrote out.mp4:
// 720 frames, 1120x480 at 30 fps"). Returns 0; throws isc3::Error on failure.
int render_slots(const Global& g, const RenderArgs& args, const SlotSeries& slots);
// Several runs as a grid of panels, `columns` per row (width and height are one arm view's; the frame
// is grid_frame_size of them). Prints one line like render_slots.
int render_panels(const Global& g, const RenderArgs& args, const std::vector<PanelRun>& panels, int columns);

}  // namespace isc3::cli
