// The video path: RGBA -> yuv420p against its formula and against ffmpeg's own conversion, encoded
// videos decoded back (upright, close to the rendered frames), the writer thread's bytes and its
// failures (ffmpeg killed, ffmpeg quitting, ffmpeg stuck): errors with ffmpeg's message, never a hang.
#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>
#include <tuple>

#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/robot/robot_model.hpp"
#include "render/renderer.hpp"
#include "render/video_writer.hpp"
#include "render/yuv.hpp"
#include "tests/support/franka_meshes.hpp"
#include "tests/support/render_scene.hpp"

namespace fs = std::filesystem;
using namespace isc3;

namespace {

const std::string kUrdf = std::string(ISC3_SOURCE_DIR) + "/assets/panda/panda.urdf";
const std::string kOfficialMeshes = test_support::franka_meshes_dir(ISC3_SOURCE_DIR);  // empty: absent

// Runs body; if it has not returned after limit_s, ends the test program (a hung writer must fail the
// suite at once, not stall it until ctest's timeout).
template <class Body>
void within_seconds(double limit_s, Body body) {
  std::mutex mutex;
  std::condition_variable cv;
  bool done = false;
  std::thread watchdog([&] {
    std::unique_lock lock(mutex);
    if (!cv.wait_for(lock, std::chrono::duration<double>(limit_s), [&] { return done; })) {
      std::fprintf(stderr, "video test still running after %g s: the writer hangs\n", limit_s);
      std::_Exit(3);
    }
  });
  struct Stop {  // also when body returns through a fatal assertion or an exception
    std::mutex& mutex;
    std::condition_variable& cv;
    bool& done;
    std::thread& watchdog;
    ~Stop() {
      {
        std::lock_guard lock(mutex);
        done = true;
      }
      cv.notify_all();
      watchdog.join();
    }
  } stop{mutex, cv, done, watchdog};
  body();
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Frames rendered once per size for the whole file: RGBA bottom-up (what the writer takes) and RGB top-down.
struct Frames {
  int width = 0, height = 0;
  std::vector<std::vector<uint8_t>> rgba, rgb;
};
const Frames& panda_frames(int width, int height, int count) {
  static std::map<std::tuple<int, int, int>, Frames> cache;
  Frames& f = cache[{width, height, count}];
  if (!f.rgba.empty()) return f;
  const RobotModel robot = RobotModel::load_urdf(kUrdf, kOfficialMeshes);
  Renderer r(width, height);
  r.set_robot(robot);
  f.width = width;
  f.height = height;
  for (int k = 0; k < count; ++k) {
    r.draw(test_support::moving_panda_frame(robot, 3 * k));
    f.rgba.emplace_back(r.rgba_bottom_up(), r.rgba_bottom_up() + size_t(width) * height * 4);
    f.rgb.emplace_back(size_t(width) * height * 3);
    r.read_rgb(f.rgb.back().data());
  }
  return f;
}

struct Planes {
  std::vector<int> y, u, v;  // width x height, then (width / 2) x (height / 2) each
};
Planes split(const uint8_t* yuv, int w, int h) {
  const size_t luma = size_t(w) * h, chroma = luma / 4;
  return {std::vector<int>(yuv, yuv + luma), std::vector<int>(yuv + luma, yuv + luma + chroma),
          std::vector<int>(yuv + luma + chroma, yuv + luma + 2 * chroma)};
}

// The formula of render/yuv.hpp in double precision, from top-down RGB.
Planes reference_yuv(const std::vector<uint8_t>& rgb, int w, int h) {
  Planes p;
  auto level = [](double x) { return int(std::floor(x + 0.5)); };
  for (int i = 0; i < w * h; ++i) {
    const double r = rgb[3 * size_t(i)], g = rgb[3 * size_t(i) + 1], b = rgb[3 * size_t(i) + 2];
    p.y.push_back(level(16 + (65.481 * r + 128.553 * g + 24.966 * b) / 255));
  }
  for (int y = 0; y < h; y += 2)
    for (int x = 0; x < w; x += 2) {
      double m[3] = {0, 0, 0};
      for (int d = 0; d < 4; ++d)
        for (int c = 0; c < 3; ++c) m[c] += 0.25 * rgb[(size_t(y + d / 2) * w + x + d % 2) * 3 + c];
      p.u.push_back(level(128 + (-37.797 * m[0] - 74.203 * m[1] + 112.0 * m[2]) / 255));
      p.v.push_back(level(128 + (112.0 * m[0] - 93.786 * m[1] - 18.214 * m[2]) / 255));
    }
  return p;
}

int max_difference(const std::vector<int>& a, const std::vector<int>& b) {
  EXPECT_EQ(a.size(), b.size());
  int d = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

double psnr_db(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += double(int(a[i]) - int(b[i])) * double(int(a[i]) - int(b[i]));
  const double mse = sum / double(a.size());
  return mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99.0;
}

std::vector<uint8_t> mirrored(const std::vector<uint8_t>& rgb, int w, int h) {
  std::vector<uint8_t> m(rgb.size());
  for (int y = 0; y < h; ++y) std::copy_n(&rgb[size_t(h - 1 - y) * w * 3], size_t(w) * 3, &m[size_t(y) * w * 3]);
  return m;
}

// All frames of a video, decoded by ffmpeg to RGB24 (top-down).
std::vector<std::vector<uint8_t>> decode_rgb(const std::string& path, int w, int h) {
  const std::string command = "ffmpeg -hide_banner -loglevel error -i '" + path + "' -f rawvideo -pix_fmt rgb24 -";
  FILE* pipe = popen(command.c_str(), "r");
  std::vector<std::vector<uint8_t>> frames;
  if (!pipe) return frames;
  std::vector<uint8_t> frame(size_t(w) * h * 3);
  while (std::fread(frame.data(), 1, frame.size(), pipe) == frame.size()) frames.push_back(frame);
  pclose(pipe);
  return frames;
}

void encode(const std::string& path, const Frames& f, const VideoOptions& options) {
  VideoWriter video(path, f.width, f.height, 30, options);
  for (const auto& rgba : f.rgba) video.add_frame_rgba(rgba.data());
  video.finish();
}

VideoOptions pixels_and_queue(bool convert_to_yuv, int queue_frames) {
  VideoOptions o;
  o.convert_to_yuv = convert_to_yuv;
  o.queue_frames = queue_frames;
  return o;
}

// A stand-in for ffmpeg: a shell script that writes its pid to pid_file and then runs body.
std::string fake_ffmpeg(const std::string& name, const std::string& body, const std::string& pid_file) {
  const std::string path = test_support::render_test_out_dir() + "/" + name;
  {
    std::ofstream f(path);
    f << "#!/bin/sh\necho $$ > '" << pid_file << "'\n" << body << "\n";
  }
  fs::permissions(path, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec);
  return path;
}

pid_t read_pid(const std::string& pid_file) {
  for (int i = 0; i < 1000; ++i) {  // the script writes it as it starts
    std::ifstream in(pid_file);
    pid_t pid = 0;
    if (in >> pid && pid > 0) return pid;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return -1;
}

// true once the process is gone and reaped (a zombie still answers kill(pid, 0)).
bool reaped(pid_t pid) { return kill(pid, 0) != 0 && errno == ESRCH; }

void expect_no_files(const std::string& path) {
  EXPECT_FALSE(fs::exists(path)) << path;
  EXPECT_FALSE(fs::exists(path + ".partial")) << path;
  EXPECT_FALSE(fs::exists(path + ".ffmpeg.log")) << path;
}

}  // namespace

// The conversion of a rendered frame (the Panda, trails, markers, text) against the formula computed here
// in double precision from read_rgb's top-down RGB: within 1 level on every plane.
TEST(Video, YuvConversionFollowsTheBt601Formula) {
  const Frames& f = panda_frames(640, 480, 1);
  std::vector<uint8_t> yuv(yuv420p_bytes(640, 480));
  rgba_to_yuv420p(f.rgba[0].data(), 640, 480, /*bottom_up=*/true, yuv.data());
  const Planes got = split(yuv.data(), 640, 480), want = reference_yuv(f.rgb[0], 640, 480);
  EXPECT_LE(max_difference(got.y, want.y), 1);
  EXPECT_LE(max_difference(got.u, want.u), 1);
  EXPECT_LE(max_difference(got.v, want.v), 1);
  // Not a flat picture: the planes span the background, the arm and the coloured trails.
  EXPECT_GT(*std::max_element(got.y.begin(), got.y.end()) - *std::min_element(got.y.begin(), got.y.end()), 120);
  EXPECT_GT(*std::max_element(got.u.begin(), got.u.end()) - *std::min_element(got.u.begin(), got.u.end()), 60);
  EXPECT_GT(*std::max_element(got.v.begin(), got.v.end()) - *std::min_element(got.v.begin(), got.v.end()), 60);
  // Extremes: black, white and the primaries land on the limited range's levels.
  std::vector<uint8_t> block(2 * 2 * 4), out(yuv420p_bytes(2, 2));
  const int colours[5][3] = {{0, 0, 0}, {255, 255, 255}, {255, 0, 0}, {0, 255, 0}, {0, 0, 255}};
  const int expected[5][3] = {{16, 128, 128}, {235, 128, 128}, {81, 90, 240}, {145, 54, 34}, {41, 240, 110}};
  for (int c = 0; c < 5; ++c) {
    for (int p = 0; p < 4; ++p)
      for (int k = 0; k < 4; ++k) block[4 * size_t(p) + k] = uint8_t(k < 3 ? colours[c][k] : 255);
    rgba_to_yuv420p(block.data(), 2, 2, false, out.data());
    EXPECT_EQ(int(out[0]), expected[c][0]) << "colour " << c;
    EXPECT_EQ(int(out[4]), expected[c][1]) << "colour " << c;
    EXPECT_EQ(int(out[5]), expected[c][2]) << "colour " << c;
  }
  // bottom_up flips: a top-down copy of the frame converts to the same bytes without it.
  std::vector<uint8_t> top_down(f.rgba[0].size()), yuv_top_down(yuv.size());
  for (int y = 0; y < 480; ++y) std::copy_n(&f.rgba[0][size_t(479 - y) * 640 * 4], 640 * 4, &top_down[size_t(y) * 640 * 4]);
  rgba_to_yuv420p(top_down.data(), 640, 480, false, yuv_top_down.data());
  EXPECT_EQ(yuv_top_down, yuv);
  EXPECT_THROW(rgba_to_yuv420p(top_down.data(), 639, 480, false, yuv.data()), Error);
}

// The same frame converted by ffmpeg (swscale, as the RGBA path had it do): Y within 1 level of ffmpeg's
// default; Cb and Cr within 1 level of swscale's 2x2 area filter, and close to its default bicubic one,
// which reaches a few levels further than the 2x2 block at sharp colour edges.
TEST(Video, YuvConversionMatchesFfmpegs) {
  const Frames& f = panda_frames(640, 480, 1);
  std::vector<uint8_t> yuv(yuv420p_bytes(640, 480));
  rgba_to_yuv420p(f.rgba[0].data(), 640, 480, true, yuv.data());
  const Planes got = split(yuv.data(), 640, 480);
  const std::string raw = test_support::render_test_out_dir() + "/frame.rgba";
  {
    std::ofstream out(raw, std::ios::binary);
    out.write(reinterpret_cast<const char*>(f.rgba[0].data()), std::streamsize(f.rgba[0].size()));
  }
  for (const std::string flags : {"", "area"}) {
    const std::string command = "ffmpeg -hide_banner -loglevel error -f rawvideo -pix_fmt rgba -s 640x480 -i '" + raw + "' " +
                                (flags.empty() ? "" : "-sws_flags " + flags + " ") + "-vf vflip -pix_fmt yuv420p -f rawvideo -";
    FILE* pipe = popen(command.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    std::vector<uint8_t> theirs(yuv.size());
    const size_t n = std::fread(theirs.data(), 1, theirs.size(), pipe);
    pclose(pipe);
    ASSERT_EQ(n, theirs.size()) << command;
    const Planes ffmpeg = split(theirs.data(), 640, 480);
    EXPECT_LE(max_difference(got.y, ffmpeg.y), 1) << "flags '" << flags << "'";
    if (flags == "area") {
      EXPECT_LE(max_difference(got.u, ffmpeg.u), 1);
      EXPECT_LE(max_difference(got.v, ffmpeg.v), 1);
    } else {  // bicubic: most chroma samples equal, the rest at edges
      int far = 0;
      for (size_t i = 0; i < got.u.size(); ++i) far += std::abs(got.u[i] - ffmpeg.u[i]) > 1 || std::abs(got.v[i] - ffmpeg.v[i]) > 1;
      EXPECT_LT(far, int(got.u.size() / 20)) << far << " of " << got.u.size();  // 1.0 % measured
    }
  }
}

// Encoded and decoded again by ffmpeg, each frame is the rendered one up to H.264's loss (crf 20), and
// upright: far closer to the rendered frame than to its vertical mirror or to the next frame. Both ways
// of feeding ffmpeg, through the writer thread.
TEST(Video, EncodedVideoDecodesUprightCloseToTheRenderedFrames) {
  const Frames& f = panda_frames(640, 480, 6);
  for (const bool yuv : {true, false}) {
    const std::string path = test_support::render_test_out_dir() + (yuv ? "/upright_yuv.mp4" : "/upright_rgba.mp4");
    encode(path, f, pixels_and_queue(yuv, 3));
    const auto decoded = decode_rgb(path, 640, 480);
    ASSERT_EQ(decoded.size(), f.rgb.size()) << path;
    for (size_t k = 0; k < decoded.size(); ++k) {
      const double same = psnr_db(decoded[k], f.rgb[k]);
      const double mirror = psnr_db(decoded[k], mirrored(f.rgb[k], 640, 480));
      const double next = psnr_db(decoded[k], f.rgb[(k + 1) % f.rgb.size()]);
      EXPECT_GT(same, 33.0) << path << " frame " << k;  // 36.2-37.0 dB measured (official meshes)
      EXPECT_LT(mirror, 20.0) << path << " frame " << k;  // 12.5 dB
      EXPECT_GT(same, next + 6.0) << path << " frame " << k;  // the next frame: 22-25 dB
    }
  }
}

// The writer thread changes when frames are sent, not what: the same frames give the same MP4 bytes
// with and without it, and again on a second run. The yuv420p path differs from the RGBA path only by
// the chroma filter (a 2x2 mean here, swscale's bicubic there), so their bytes differ; the decoded
// frames agree closely.
TEST(Video, SameFramesGiveTheSameBytes) {
  const Frames& f = panda_frames(320, 240, 8);
  const std::string dir = test_support::render_test_out_dir();
  std::map<std::string, std::string> bytes;
  for (const bool yuv : {true, false})
    for (const int queue : {0, 3, 2}) {
      const std::string name = std::string(yuv ? "yuv" : "rgba") + "_queue" + std::to_string(queue);
      encode(dir + "/same_" + name + ".mp4", f, pixels_and_queue(yuv, queue));
      bytes[name] = read_file(dir + "/same_" + name + ".mp4");
      ASSERT_GT(bytes[name].size(), 1000u) << name;
    }
  EXPECT_EQ(bytes["yuv_queue3"], bytes["yuv_queue0"]);
  EXPECT_EQ(bytes["yuv_queue2"], bytes["yuv_queue0"]);
  EXPECT_EQ(bytes["rgba_queue3"], bytes["rgba_queue0"]);
  EXPECT_EQ(bytes["rgba_queue2"], bytes["rgba_queue0"]);
  encode(dir + "/same_again.mp4", f, VideoOptions{});
  EXPECT_EQ(read_file(dir + "/same_again.mp4"), bytes["yuv_queue3"]);
  EXPECT_NE(bytes["yuv_queue3"], bytes["rgba_queue3"]);
  const auto from_yuv = decode_rgb(dir + "/same_yuv_queue3.mp4", 320, 240);
  const auto from_rgba = decode_rgb(dir + "/same_rgba_queue3.mp4", 320, 240);
  ASSERT_EQ(from_yuv.size(), f.rgb.size());
  ASSERT_EQ(from_rgba.size(), f.rgb.size());
  for (size_t k = 0; k < f.rgb.size(); ++k) EXPECT_GT(psnr_db(from_yuv[k], from_rgba[k]), 38.0) << "frame " << k;  // 41.4-43.2 dB
}

// ffmpeg killed (SIGKILL) mid-stream: add_frame_rgba or finish throws isc3::Error naming the signal,
// within seconds, and leaves neither the video nor its temporaries; the child is reaped.
TEST(Video, KilledFfmpegGivesAnErrorNotAHang) {
  const Frames& f = panda_frames(320, 240, 4);
  for (const bool yuv : {true, false})
    for (const int queue : {3, 0}) {
      const std::string pid_file = test_support::render_test_out_dir() + "/killed.pid", path = test_support::render_test_out_dir() + "/killed.mp4";
      fs::remove(pid_file);
      fs::remove(path);
      VideoOptions o = pixels_and_queue(yuv, queue);
      o.ffmpeg = fake_ffmpeg("ffmpeg_to_kill.sh", "exec ffmpeg \"$@\"", pid_file);
      std::string message;
      pid_t pid = -1;
      within_seconds(60, [&] {
        try {
          VideoWriter video(path, 320, 240, 30, o);
          pid = read_pid(pid_file);
          ASSERT_GT(pid, 0);
          for (int k = 0; k < 5000; ++k) {
            if (k == 4) {
              ASSERT_EQ(kill(pid, SIGKILL), 0);
            }
            video.add_frame_rgba(f.rgba[size_t(k) % f.rgba.size()].data());
          }
          video.finish();
        } catch (const Error& e) {
          message = e.what();
        }
      });
      SCOPED_TRACE(std::string(yuv ? "yuv420p" : "rgba") + ", queue " + std::to_string(queue));
      EXPECT_NE(message.find("signal 9"), std::string::npos) << message;
      EXPECT_NE(message.find(path), std::string::npos) << message;
      EXPECT_TRUE(pid > 0 && reaped(pid));
      expect_no_files(path);
    }
}

// An ffmpeg that reads a little and quits with a complaint: the complaint is in the error, whether the
// writer thread or finish() notices first.
TEST(Video, FfmpegQuittingMidStreamIsReportedWithItsMessage) {
  const Frames& f = panda_frames(320, 240, 4);
  for (const int queue : {3, 0}) {
    const std::string pid_file = test_support::render_test_out_dir() + "/quits.pid", path = test_support::render_test_out_dir() + "/quits.mp4";
    VideoOptions o = pixels_and_queue(true, queue);
    o.ffmpeg = fake_ffmpeg("ffmpeg_that_quits.sh", "head -c 400000 > /dev/null\necho 'fake ffmpeg: No space left on device' >&2\nexit 1",
                           pid_file);
    std::string message;
    int added = 0;
    within_seconds(60, [&] {
      try {
        VideoWriter video(path, 320, 240, 30, o);
        for (; added < 2000; ++added) video.add_frame_rgba(f.rgba[size_t(added) % f.rgba.size()].data());
        video.finish();
      } catch (const Error& e) {
        message = e.what();
      }
    });
    SCOPED_TRACE("queue " + std::to_string(queue) + ", " + std::to_string(added) + " frames added");
    EXPECT_NE(message.find("fake ffmpeg: No space left on device"), std::string::npos) << message;
    EXPECT_NE(message.find("exit code 1"), std::string::npos) << message;
    expect_no_files(path);
  }
}

// Destroyed without finish() while the writer thread waits in send() for a child that neither reads nor
// ends on SIGTERM: the destructor returns after the grace period (SIGKILL), reaps the child, leaves no
// files. The frames (4K, 12 MB each in yuv420p) exceed the socket's buffer, so the send does wait.
TEST(Video, DestructorDoesNotHangOnAStuckFfmpeg) {
  const int w = 3840, h = 2160;
  const std::vector<uint8_t> frame(size_t(w) * h * 4, 90);
  const std::string pid_file = test_support::render_test_out_dir() + "/stuck.pid", path = test_support::render_test_out_dir() + "/stuck.mp4";
  fs::remove(pid_file);
  VideoOptions o;
  o.ffmpeg = fake_ffmpeg("ffmpeg_stuck.sh", "trap '' TERM\nwhile :; do sleep 1; done", pid_file);
  pid_t pid = -1;
  double elapsed_s = -1;
  within_seconds(60, [&] {
    auto video = std::make_unique<VideoWriter>(path, w, h, 30, o);
    pid = read_pid(pid_file);
    for (int k = 0; k < o.queue_frames; ++k) video->add_frame_rgba(frame.data());  // fills the queue: no wait
    const auto t0 = std::chrono::steady_clock::now();
    video.reset();
    elapsed_s = seconds_since(t0);
  });
  EXPECT_GT(pid, 0);
  EXPECT_TRUE(reaped(pid));
  EXPECT_LT(elapsed_s, 20.0);  // the 5 s grace, then SIGKILL
  expect_no_files(path);

  // A working ffmpeg stopped mid-stream the same way ends at once.
  const std::string path2 = test_support::render_test_out_dir() + "/abandoned.mp4";
  o.ffmpeg = fake_ffmpeg("ffmpeg_abandoned.sh", "exec ffmpeg \"$@\"", pid_file);
  fs::remove(pid_file);
  const Frames& f = panda_frames(320, 240, 4);
  within_seconds(60, [&] {
    auto video = std::make_unique<VideoWriter>(path2, 320, 240, 30, o);
    pid = read_pid(pid_file);
    for (const auto& rgba : f.rgba) video->add_frame_rgba(rgba.data());
    const auto t0 = std::chrono::steady_clock::now();
    video.reset();
    elapsed_s = seconds_since(t0);
  });
  EXPECT_TRUE(pid > 0 && reaped(pid));
  EXPECT_LT(elapsed_s, 4.0);
  expect_no_files(path2);
}

// An ffmpeg that neither reads nor ends (nor heeds SIGTERM), and one that reads every frame but never
// ends: with stall_timeout_ms = 400 add_frame_rgba (the first) or finish (the second) throws an error
// that names the timeout, within seconds; the child is reaped and no file is left.
TEST(Video, AStuckFfmpegIsStoppedAfterTheStallTimeout) {
  const Frames& f = panda_frames(320, 240, 4);
  struct Stuck {
    const char* name;
    const char* body;
    const char* expect;
  };
  for (const Stuck& s : {Stuck{"ffmpeg_reads_nothing.sh", "trap '' TERM\nwhile :; do sleep 1; done", "read nothing of frame"},
                         Stuck{"ffmpeg_never_ends.sh", "cat > /dev/null\ntrap '' TERM\nwhile :; do sleep 1; done",
                               "did not end within 400 ms"}})
    for (const int queue : {3, 0}) {
      SCOPED_TRACE(std::string(s.name) + ", queue " + std::to_string(queue));
      const std::string pid_file = test_support::render_test_out_dir() + "/stalled.pid",
                        path = test_support::render_test_out_dir() + "/stalled.mp4";
      fs::remove(pid_file);
      VideoOptions o = pixels_and_queue(true, queue);
      o.stall_timeout_ms = 400;
      o.ffmpeg = fake_ffmpeg(s.name, s.body, pid_file);
      std::string message;
      pid_t pid = -1;
      double elapsed_s = -1;
      within_seconds(60, [&] {
        const auto t0 = std::chrono::steady_clock::now();
        try {
          VideoWriter video(path, 320, 240, 30, o);
          pid = read_pid(pid_file);
          for (int k = 0; k < 400; ++k) video.add_frame_rgba(f.rgba[size_t(k) % f.rgba.size()].data());
          video.finish();
        } catch (const Error& e) {
          message = e.what();
        }
        elapsed_s = seconds_since(t0);
      });
      EXPECT_NE(message.find(s.expect), std::string::npos) << message;
      EXPECT_NE(message.find("stall_timeout_ms"), std::string::npos) << message;
      EXPECT_NE(message.find(path), std::string::npos) << message;
      EXPECT_LT(elapsed_s, 15.0);  // the timeout, and for one that ignores EOF the 5 s grace before SIGKILL
      EXPECT_TRUE(pid > 0 && reaped(pid));
      expect_no_files(path);
    }
  VideoOptions bad;
  bad.stall_timeout_ms = 0;
  EXPECT_THROW(VideoWriter(test_support::render_test_out_dir() + "/bad.mp4", 320, 240, 30, bad), Error);
}

// The H.264 stream carries its colour description: the BT.601 matrix and limited range of the
// conversion, sRGB's primaries and transfer (docs/render.md "Colour"), as ffprobe reads them.
TEST(Video, TheStreamCarriesItsColourTags) {
  const Frames& f = panda_frames(320, 240, 4);
  for (const bool yuv : {true, false}) {
    const std::string path = test_support::render_test_out_dir() + "/tagged.mp4";
    encode(path, f, pixels_and_queue(yuv, 3));
    const std::string command = "ffprobe -v error -select_streams v:0 -show_entries "
                                "stream=color_space,color_primaries,color_transfer,color_range -of default=nw=1 '" +
                                path + "'";
    FILE* pipe = popen(command.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    std::string out;
    char buf[256];
    while (fgets(buf, sizeof buf, pipe)) out += buf;
    ASSERT_EQ(pclose(pipe), 0) << command;
    SCOPED_TRACE(yuv ? "yuv420p frames" : "rgba frames");
    EXPECT_NE(out.find("color_range=tv"), std::string::npos) << out;
    EXPECT_NE(out.find("color_space=smpte170m"), std::string::npos) << out;
    EXPECT_NE(out.find("color_primaries=bt709"), std::string::npos) << out;
    EXPECT_NE(out.find("color_transfer=iec61966-2-1"), std::string::npos) << out;
  }
}
