#pragma once
// MP4 (H.264) videos: raw RGBA frames are piped to Debian's `ffmpeg` (libx264). The file appears under
// its name only when finish() succeeds: ffmpeg writes a temporary next to it, renamed at the end.
#include <cstdint>
#include <string>
#include <sys/types.h>

namespace isc3 {

struct VideoOptions {
  std::string ffmpeg = "ffmpeg";   // program name (PATH) or path
  std::string preset = "veryfast"; // x264 preset: ultrafast .. veryslow
  int crf = 20;                    // x264 quality, 0 (lossless) .. 51; 18-23 looks clean for renders
  bool bottom_up = true;           // frames arrive bottom row first (OpenGL), flipped by ffmpeg
};

class VideoWriter {
 public:
  // width and height must be even (yuv420p); fps > 0. Starts ffmpeg; throws isc3::Error if it cannot.
  VideoWriter(const std::string& path, int width, int height, double fps, const VideoOptions& options = {});
  ~VideoWriter();  // without finish(): stops ffmpeg and removes the temporary, leaving no file
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // One frame of width x height RGBA pixels (row order per VideoOptions::bottom_up).
  void add_frame_rgba(const uint8_t* rgba);
  // Closes the pipe, waits for ffmpeg, renames the temporary to the path. Throws isc3::Error with
  // ffmpeg's message if encoding failed.
  void finish();

  int64_t frames() const { return frames_; }
  const std::string& path() const { return path_; }

 private:
  [[noreturn]] void fail(const std::string& what);
  void stop_child();
  std::string path_, temp_path_, log_path_;
  int width_, height_;
  int fd_ = -1;       // our end of the socket pair whose other end is ffmpeg's stdin
  pid_t pid_ = -1;
  int64_t frames_ = 0;
};

}  // namespace isc3
