// Frames per second of the OSMesa renderer at 640x480 on a realistic video frame: the Panda moving
// through a pose sequence, 2 s of pen and hand trails, transmitted markers, the text overlay.
// Cases: the project's meshes (assets/panda) and the official Franka meshes (if found) at full detail
// (134 924 triangles, mesh_cell_m = 0) and simplified (the mesh_cell_m < 0 option), without and with 4x
// MSAA, rendering alone and rendering plus H.264 encoding through ffmpeg. The encoding cases at full
// detail come in the video writer's four ways: frames converted to yuv420p here or sent as RGBA for
// ffmpeg to convert, through the writer thread's queue or sent by the rendering thread ("blocking").
// The cases run interleaved: every round times one block of frames of each case in turn, so that load
// swings on the shared machine hit all cases alike; the table gives the median and the best block.
// Target: >= 60 fps with the official meshes at full detail, encoding included. For scale: a scene of
// 5 000 triangles rendered at 158-230 fps on this machine.
//
//   build/bin/bench_render [--rounds N] [--frames N] [--only TEXT] [--official DIR] [--snapshot DIR]
//
// --only runs the cases whose name contains TEXT (or one of TEXT|TEXT...); --snapshot writes the first frame of each render-only
// case as a PNG (and times nothing).
// The official meshes: --official DIR, else tests/support/franka_meshes.hpp's search path.
#include <sys/resource.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "core/robot/robot_model.hpp"
#include "render/renderer.hpp"
#include "render/video_writer.hpp"
#include "tests/support/franka_meshes.hpp"
#include "tests/support/render_scene.hpp"
#include "tests/support/bench_stats.hpp"

namespace fs = std::filesystem;
using namespace isc3;

using isc3::test_support::median;

namespace {

constexpr int kWidth = 640, kHeight = 480;
const std::string kUrdf = std::string(ISC3_SOURCE_DIR) + "/assets/panda/panda.urdf";

double wall_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
// CPU time of this process (all llvmpipe threads) and of finished children (ffmpeg), seconds.
double process_cpu_s() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
double children_cpu_s() {
  rusage u;
  getrusage(RUSAGE_CHILDREN, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Case {
  std::string name;
  bool official;
  double mesh_cell_m;  // RenderOptions::mesh_cell_m: 0 full detail, < 0 simplified for the default view
  int msaa;
  bool encode;
  VideoOptions video;
  RobotModel robot;
  std::unique_ptr<Renderer> renderer;  // built once: loading meshes is not what is measured
  std::vector<double> ms_per_frame, cpu_ms, ffmpeg_ms, add_frame_ms;  // one entry per round
};

// One block: `frames` frames rendered (and read back as the C ABI's rgb_array does), or rendered and
// encoded as one clip, ffmpeg's start-up and final flush included.
void time_block(Case& c, int frames, int first_frame) {
  std::vector<uint8_t> rgb(size_t(kWidth) * kHeight * 3);
  const std::string path = (fs::temp_directory_path() / "isc3_bench_render.mp4").string();
  const double wall0 = wall_s(), cpu0 = process_cpu_s(), child0 = children_cpu_s();
  double in_add_frame_s = 0;
  if (c.encode) {
    VideoWriter video(path, kWidth, kHeight, 30, c.video);
    for (int f = 0; f < frames; ++f) {
      c.renderer->draw(test_support::moving_panda_frame(c.robot, first_frame + f));
      const double t0 = wall_s();
      video.add_frame_rgba(c.renderer->rgba_bottom_up());
      in_add_frame_s += wall_s() - t0;
    }
    video.finish();
  } else {
    for (int f = 0; f < frames; ++f) {
      c.renderer->draw(test_support::moving_panda_frame(c.robot, first_frame + f));
      c.renderer->read_rgb(rgb.data());
    }
  }
  c.ms_per_frame.push_back(1e3 * (wall_s() - wall0) / frames);
  c.cpu_ms.push_back(1e3 * (process_cpu_s() - cpu0) / frames);
  c.ffmpeg_ms.push_back(1e3 * (children_cpu_s() - child0) / frames);
  c.add_frame_ms.push_back(1e3 * in_add_frame_s / frames);
  if (c.encode) fs::remove(path);
}

}  // namespace

int main(int argc, char** argv) {
  int rounds = 5, frames = 120;
  std::string only, snapshot_dir, official_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--rounds" && has_value) rounds = std::atoi(argv[++i]);
    else if (a == "--frames" && has_value) frames = std::atoi(argv[++i]);
    else if (a == "--only" && has_value) only = argv[++i];
    else if (a == "--official" && has_value) official_dir = argv[++i];
    else if (a == "--snapshot" && has_value) snapshot_dir = argv[++i];
    else {
      std::cerr << "bench_render: unknown argument '" << a
                << "'; usage: bench_render [--rounds N] [--frames N] [--only TEXT] [--official DIR] [--snapshot DIR]\n";
      return 2;
    }
  }
  if (rounds < 1 || frames < 1) {
    std::cerr << "bench_render: --rounds and --frames must be at least 1\n";
    return 2;
  }
  try {
    if (official_dir.empty()) official_dir = test_support::franka_meshes_dir(ISC3_SOURCE_DIR);
    else if (!test_support::holds_franka_meshes(official_dir)) throw std::runtime_error("no visual/link0.dae under --official " + official_dir);
    std::vector<Case> cases;
    auto add = [&](std::string name, bool official, double cell, int msaa, bool encode, VideoOptions video = {}) {
      bool wanted = only.empty();
      for (size_t from = 0; !wanted && from <= only.size();) {  // alternatives separated by '|'
        const size_t bar = std::min(only.find('|', from), only.size());
        wanted = name.find(only.substr(from, bar - from)) != std::string::npos;
        from = bar + 1;
      }
      if (!wanted) return;
      if (official && official_dir.empty()) return;
      cases.push_back({std::move(name), official, cell, msaa, encode, video, {}, nullptr, {}, {}, {}, {}});
    };
    VideoOptions rgba_blocking, rgba_queued, yuv_blocking;  // the default: yuv420p through the queue
    rgba_blocking.convert_to_yuv = rgba_queued.convert_to_yuv = false;
    rgba_blocking.queue_frames = yuv_blocking.queue_frames = 0;
    add("project meshes", false, -1, 0, false);
    add("project meshes, encode", false, -1, 0, true);
    add("official full detail", true, 0, 0, false);
    add("official full detail, encode", true, 0, 0, true);
    add("official full detail, encode (rgba, blocking)", true, 0, 0, true, rgba_blocking);
    add("official full detail, encode (rgba, queued)", true, 0, 0, true, rgba_queued);
    add("official full detail, encode (yuv, blocking)", true, 0, 0, true, yuv_blocking);
    add("official simplified", true, -1, 0, false);
    add("official simplified, encode", true, -1, 0, true);
    add("official 4x MSAA, full detail", true, 0, 4, false);
    add("official 4x MSAA, full detail, encode", true, 0, 4, true);
    if (cases.empty()) throw std::runtime_error("no case matches --only '" + only + "'");
    for (Case& c : cases) {
      c.robot = RobotModel::load_urdf(kUrdf, c.official ? official_dir : "");
      RenderOptions o;
      o.msaa_samples = c.msaa;
      o.mesh_cell_m = c.mesh_cell_m;
      c.renderer = std::make_unique<Renderer>(kWidth, kHeight, o);
      c.renderer->set_robot(c.robot);
      c.renderer->draw(test_support::moving_panda_frame(c.robot, 0));  // compiles the shaders llvmpipe builds on first use
      if (!snapshot_dir.empty() && !c.encode) {
        fs::create_directories(snapshot_dir);
        std::string file = c.name;
        for (char& ch : file) ch = std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
        c.renderer->save_png(snapshot_dir + "/" + file + ".png");
      }
    }
    if (!snapshot_dir.empty()) {
      std::cout << "wrote the PNGs of the render-only cases to " << snapshot_dir << "\n";
      return 0;
    }
    const char* threads = std::getenv("LP_NUM_THREADS");
    std::printf("bench_render: %dx%d, %s, LP_NUM_THREADS=%s, %d rounds x %d frames per case, interleaved\n", kWidth, kHeight,
                cases.front().renderer->gl_renderer().c_str(), threads ? threads : "?", rounds, frames);
    std::printf("official meshes: %s\n", official_dir.empty() ? (std::string("not found (") + test_support::franka_meshes_search_path() + ")").c_str()
                                                               : official_dir.c_str());
    for (int r = 0; r < rounds; ++r)
      for (Case& c : cases) time_block(c, frames, r * frames);
    std::printf("\n%-47s %9s %9s %9s %9s %9s %10s %10s\n", "case", "triangles", "ms/frame", "fps", "best fps", "cpu ms", "ffmpeg", "add_frame");
    std::printf("%-47s %9s %9s %9s %9s %9s %10s %10s\n", "", "", "(median)", "(median)", "", "(median)", "cpu ms", "ms");
    for (const Case& c : cases) {
      const double ms = median(c.ms_per_frame), best = *std::min_element(c.ms_per_frame.begin(), c.ms_per_frame.end());
      std::printf("%-47s %9zu %9.2f %9.1f %9.1f %9.2f %10.2f %10.2f\n", c.name.c_str(), c.renderer->robot_triangles(), ms, 1e3 / ms,
                  1e3 / best, median(c.cpu_ms), c.encode ? median(c.ffmpeg_ms) : 0.0, c.encode ? median(c.add_frame_ms) : 0.0);
    }
    std::printf("\nfps: frames over wall time of a block, the median and the best of %d blocks; cpu ms: this process's\n"
                "CPU per frame over all threads (llvmpipe's rasteriser threads included), ffmpeg's in its column;\n"
                "add_frame ms: wall time per frame in VideoWriter::add_frame_rgba (conversion, copy, waiting).\n", rounds);
    if (rounds > 1) {  // per-round fps ratios of the encoding cases to the blocking ones of the same scene
      for (const char* blocking : {"(rgba, blocking)", "(yuv, blocking)"})
        for (const Case& c : cases) {
          const Case* base = nullptr;
          for (const Case& b : cases)
            if (b.encode && b.name.find(blocking) != std::string::npos && b.official == c.official && b.mesh_cell_m == c.mesh_cell_m &&
                b.msaa == c.msaa)
              base = &b;
          const bool both_blocking = c.name.find("blocking") != std::string::npos;  // such a pair is printed once
          if (!c.encode || !base || base == &c || (both_blocking && c.name < base->name)) continue;
          std::vector<double> ratio;
          for (size_t r = 0; r < c.ms_per_frame.size(); ++r) ratio.push_back(base->ms_per_frame[r] / c.ms_per_frame[r]);
          std::printf("fps ratio %s / %s: median %.3f, min %.3f, max %.3f\n", c.name.c_str(), base->name.c_str(), median(ratio),
                      *std::min_element(ratio.begin(), ratio.end()), *std::max_element(ratio.begin(), ratio.end()));
        }
    }
  } catch (const std::exception& e) {
    std::cerr << "bench_render: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
