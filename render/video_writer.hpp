#pragma once
// MP4 (H.264) videos: frames are piped to Debian's `ffmpeg` (libx264). The file appears under its name
// only when finish() succeeds: ffmpeg writes a temporary next to it, renamed at the end.
#include <cstdint>
#include <memory>
#include <string>
#include <sys/types.h>

namespace isc3 {

struct VideoOptions {
  std::string ffmpeg = "ffmpeg";   // program name (PATH) or path
  std::string preset = "veryfast"; // x264 preset: ultrafast .. veryslow
  int crf = 20;                    // x264 quality, 0 (lossless) .. 51; 18-23 looks clean for renders
  bool bottom_up = true;           // frames arrive bottom row first (OpenGL) and are flipped upright
  // true: add_frame_rgba converts each frame to yuv420p (render/yuv.hpp: BT.601, limited range, as
  // ffmpeg's default) and flips it, and ffmpeg reads 1.5 bytes a pixel that it only encodes. false: the
  // RGBA frames go as they are (4 bytes a pixel) and ffmpeg converts and flips them (swscale, vflip).
  bool convert_to_yuv = true;
  // Frames held between add_frame_rgba and a writer thread that sends them to ffmpeg: add_frame_rgba
  // returns as soon as its frame is in a free buffer (converted or copied) and waits only when all are
  // full. 0: no thread; add_frame_rgba sends the frame itself and returns when the socket has taken it.
  int queue_frames = 3;
  // How long ffmpeg may take to read a frame, or to end after the last one, before it counts as stuck:
  // it is then killed, the temporary removed, and add_frame_rgba or finish throws isc3::Error saying so.
  int stall_timeout_ms = 30000;
};

class VideoWriter {
 public:
  // width and height must be even (yuv420p); fps > 0. Starts ffmpeg; throws isc3::Error if it cannot.
  VideoWriter(const std::string& path, int width, int height, double fps, const VideoOptions& options = {});
  ~VideoWriter();  // without finish(): stops the writer and ffmpeg and removes the temporary, leaving no file
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // One frame of width x height RGBA pixels (row order per VideoOptions::bottom_up); the pointer need
  // not stay valid after the call. Throws isc3::Error with ffmpeg's message if ffmpeg stopped reading
  // (this frame or one queued before it).
  void add_frame_rgba(const uint8_t* rgba);
  // Sends the queued frames, closes the pipe, waits for ffmpeg, renames the temporary to the path.
  // Throws isc3::Error with ffmpeg's message if encoding failed.
  void finish();

  int64_t frames() const { return frames_; }
  const std::string& path() const { return path_; }

 private:
  struct Queue;
  [[noreturn]] void fail(const std::string& what);
  [[noreturn]] void fail_on_send_error(int error, int64_t frame);
  void stop_writer(bool drain);
  void stop_child();
  std::string path_, temp_path_, log_path_;
  int width_, height_;
  bool convert_ = true, bottom_up_ = true;
  size_t frame_bytes_ = 0;  // what goes to ffmpeg per frame
  int fd_ = -1;             // our end of the socket pair whose other end is ffmpeg's stdin
  pid_t pid_ = -1;
  int64_t frames_ = 0;
  int stall_timeout_ms_ = 0;  // VideoOptions::stall_timeout_ms
  std::unique_ptr<Queue> queue_;  // the frame buffers and the writer thread
};

}  // namespace isc3
