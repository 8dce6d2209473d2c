// Frames per second of the OSMesa renderer at 640x480 on a realistic video frame: the Panda moving
// through a pose sequence, 2 s of pen and hand trails, transmitted markers, the text overlay.
// Cases: the project's meshes (assets/panda) and the official Franka meshes (if present), with and
// without 4x MSAA, rendering alone and rendering plus H.264 encoding through ffmpeg.
// Reference: issue 9 measured 5 000 triangles at 158-230 fps on this machine; the target is >= 60 fps
// with the official meshes, encoding included.
//
//   build/bin/bench_render [--snapshot DIR] [--official DIR] [benchmark flags]
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <chrono>
#include <ctime>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>

#include "core/robot/robot_model.hpp"
#include "render/renderer.hpp"
#include "render/video_writer.hpp"

namespace fs = std::filesystem;
using namespace isc3;

namespace {

constexpr int kWidth = 640, kHeight = 480;
std::string g_official_dir = "/work/shared/assets/franka-meshes";
std::string g_urdf = std::string(ISC3_SOURCE_DIR) + "/assets/panda/panda.urdf";

// A smooth joint-space motion around the Panda's ready pose (hand above the workspace, pointing down).
Eigen::VectorXd pose_at(int frame) {
  const double t = frame / 30.0;
  Eigen::VectorXd q(7);
  q << 0.4 * std::sin(0.7 * t), -0.5 + 0.25 * std::sin(0.9 * t), 0.2 * std::sin(0.5 * t),
      -2.2 + 0.3 * std::sin(1.1 * t), 0.1 * std::sin(0.6 * t), 1.75 + 0.2 * std::sin(0.8 * t), 0.785;
  return q;
}

FrameState frame_state(const RobotModel& robot, int frame) {
  FrameState s;
  s.link_poses = robot.link_poses(pose_at(frame));
  const int trail_slots = 240;  // 2 s at 120 Hz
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

struct Scene {
  RobotModel robot;
  std::unique_ptr<Renderer> renderer;
};

// Built once per (meshes, msaa) pair: loading meshes is not what is measured.
Scene& scene(bool official, int msaa) {
  static std::map<std::pair<bool, int>, std::unique_ptr<Scene>> scenes;
  auto& slot = scenes[{official, msaa}];
  if (!slot) {
    slot = std::make_unique<Scene>();
    slot->robot = RobotModel::load_urdf(g_urdf, official ? g_official_dir : "");
    RenderOptions o;
    o.msaa_samples = msaa;
    slot->renderer = std::make_unique<Renderer>(kWidth, kHeight, o);
    slot->renderer->set_robot(slot->robot);
  }
  return *slot;
}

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

// fps from wall time; cpu_ms: CPU per frame summed over threads (what an idle 2-core machine divides by
// up to 2), the figure that stays comparable when other jobs share the cores.
void report(benchmark::State& state, double frames, double wall, double cpu, double child_cpu, size_t triangles) {
  state.counters["fps"] = frames / wall;
  state.counters["cpu_ms"] = 1e3 * cpu / frames;
  if (child_cpu > 0) state.counters["ffmpeg_cpu_ms"] = 1e3 * child_cpu / frames;
  state.counters["robot_triangles"] = double(triangles);
}

bool official_present() { return fs::exists(fs::path(g_official_dir) / "visual" / "link0.dae"); }

void BM_Render(benchmark::State& state, bool official, int msaa) {
  if (official && !official_present()) {
    state.SkipWithError("official meshes absent");
    return;
  }
  Scene& sc = scene(official, msaa);
  std::vector<uint8_t> rgb(size_t(kWidth) * kHeight * 3);
  int frame = 0;
  const double wall0 = wall_s(), cpu0 = process_cpu_s();
  for (auto _ : state) {
    sc.renderer->draw(frame_state(sc.robot, frame++));
    sc.renderer->read_rgb(rgb.data());  // the C ABI's rgb_array path
    benchmark::DoNotOptimize(rgb.data());
  }
  report(state, double(state.iterations()), wall_s() - wall0, process_cpu_s() - cpu0, 0, sc.renderer->robot_triangles());
}

// Render and encode a whole clip: includes ffmpeg start-up and the final flush, divided over the frames.
void BM_RenderEncode(benchmark::State& state, bool official, int msaa) {
  if (official && !official_present()) {
    state.SkipWithError("official meshes absent");
    return;
  }
  Scene& sc = scene(official, msaa);
  const int frames = int(state.range(0));
  const std::string path = (fs::temp_directory_path() / "isc3_bench_render.mp4").string();
  const double wall0 = wall_s(), cpu0 = process_cpu_s(), child0 = children_cpu_s();
  for (auto _ : state) {
    VideoWriter video(path, kWidth, kHeight, 30);
    for (int f = 0; f < frames; ++f) {
      sc.renderer->draw(frame_state(sc.robot, f));
      video.add_frame_rgba(sc.renderer->rgba_bottom_up());
    }
    video.finish();
  }
  report(state, double(state.iterations()) * frames, wall_s() - wall0, process_cpu_s() - cpu0,
         children_cpu_s() - child0, sc.renderer->robot_triangles());
  fs::remove(path);
}

void save_snapshots(const std::string& dir) {
  fs::create_directories(dir);
  for (bool official : {false, true}) {
    if (official && !official_present()) continue;
    for (int msaa : {0, 4}) {
      Scene& sc = scene(official, msaa);
      sc.renderer->draw(frame_state(sc.robot, 0));
      const std::string path = dir + (official ? "/panda_official" : "/panda_project") + "_msaa" + std::to_string(msaa) + ".png";
      sc.renderer->save_png(path);
      std::cout << "wrote " << path << " (" << sc.renderer->robot_triangles() << " robot triangles)\n";
    }
  }
}

}  // namespace

BENCHMARK_CAPTURE(BM_Render, project_meshes_msaa4, false, 4)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, project_meshes_no_msaa, false, 0)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, official_meshes_msaa4, true, 4)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, official_meshes_no_msaa, true, 0)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK_CAPTURE(BM_RenderEncode, project_meshes_msaa4, false, 4)->Arg(240)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();
BENCHMARK_CAPTURE(BM_RenderEncode, official_meshes_msaa4, true, 4)->Arg(240)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();
BENCHMARK_CAPTURE(BM_RenderEncode, official_meshes_no_msaa, true, 0)->Arg(240)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

int main(int argc, char** argv) {
  std::vector<char*> rest;
  std::string snapshot_dir;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--snapshot") == 0 && i + 1 < argc) snapshot_dir = argv[++i];
    else if (std::strcmp(argv[i], "--official") == 0 && i + 1 < argc) g_official_dir = argv[++i];
    else rest.push_back(argv[i]);
  }
  int rest_argc = int(rest.size());
  benchmark::Initialize(&rest_argc, rest.data());
  try {
    if (!snapshot_dir.empty()) {
      save_snapshots(snapshot_dir);
      return 0;
    }
    std::cout << "reference (issue 9): 5 000 triangles at 158-230 fps; target >= 60 fps with the official meshes, encoding included\n";
    benchmark::RunSpecifiedBenchmarks();
  } catch (const std::exception& e) {
    std::cerr << "bench_render: " << e.what() << "\n";
    return 1;
  }
  benchmark::Shutdown();
  return 0;
}
