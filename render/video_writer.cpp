// ffmpeg as a child process. Frames go through a socket pair rather than a pipe so that send() can use
// MSG_NOSIGNAL: if ffmpeg dies, we get EPIPE and a clear error instead of a process-ending SIGPIPE.
#include "render/video_writer.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <vector>

#include "core/error.hpp"
#include "core/fsutil.hpp"

extern char** environ;

namespace isc3 {

namespace {

std::string format_fps(double fps) {
  std::ostringstream s;
  s.precision(10);
  s << fps;
  return s.str();
}

std::string tail_of_file(const std::string& path, size_t max_chars) {
  std::string text;
  try {
    text = read_file(path, 1 << 20);
  } catch (const Error&) {
    return "";
  }
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  if (text.size() > max_chars) text = "..." + text.substr(text.size() - max_chars);
  return text;
}

}  // namespace

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps, const VideoOptions& options)
    : path_(path), width_(width), height_(height) {
  if (width <= 0 || height <= 0 || width % 2 || height % 2)
    throw Error("video " + path + ": size " + std::to_string(width) + "x" + std::to_string(height) +
                " must be positive and even (H.264 yuv420p)");
  if (!(fps > 0) || !std::isfinite(fps)) throw Error("video " + path + ": fps must be > 0, got " + format_fps(fps));
  if (options.crf < 0 || options.crf > 51) throw Error("video " + path + ": crf must be in 0..51");
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) make_dirs(parent.string());
  temp_path_ = path + ".partial";
  log_path_ = path + ".ffmpeg.log";

  std::vector<std::string> args = {options.ffmpeg, "-hide_banner", "-loglevel", "error", "-y",
                                   "-f", "rawvideo", "-pix_fmt", "rgba",
                                   "-s", std::to_string(width) + "x" + std::to_string(height),
                                   "-r", format_fps(fps), "-i", "-"};
  if (options.bottom_up) args.insert(args.end(), {"-vf", "vflip"});
  args.insert(args.end(), {"-c:v", "libx264", "-preset", options.preset, "-crf", std::to_string(options.crf),
                           "-pix_fmt", "yuv420p", "-movflags", "+faststart", "-f", "mp4", temp_path_});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  int sockets[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sockets) != 0)
    throw Error("video " + path + ": socketpair failed: " + std::strerror(errno));
  const int send_buffer_bytes = 4 << 20;  // fewer context switches per frame; capped by the kernel
  setsockopt(sockets[0], SOL_SOCKET, SO_SNDBUF, &send_buffer_bytes, sizeof send_buffer_bytes);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, sockets[1], STDIN_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int rc = posix_spawnp(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(sockets[1]);
  if (rc != 0) {
    close(sockets[0]);
    pid_ = -1;
    std::remove(log_path_.c_str());
    throw Error("video " + path + ": cannot start '" + options.ffmpeg + "': " + std::strerror(rc) +
                (rc == ENOENT ? " (install Debian's ffmpeg: apt-get install ffmpeg)" : ""));
  }
  fd_ = sockets[0];
}

VideoWriter::~VideoWriter() {
  if (pid_ > 0) {
    stop_child();
    std::remove(temp_path_.c_str());
    std::remove(log_path_.c_str());
  }
}

void VideoWriter::stop_child() {
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    int status = 0;
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {}
  }
  pid_ = -1;
}

void VideoWriter::fail(const std::string& what) {
  // Let ffmpeg finish writing its complaint before reading it.
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
  int status = 0;
  if (pid_ > 0) while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {}
  pid_ = -1;
  const std::string log = tail_of_file(log_path_, 600);
  std::remove(temp_path_.c_str());
  std::remove(log_path_.c_str());
  throw Error("video " + path_ + ": " + what + (log.empty() ? "" : "; ffmpeg said: " + log));
}

void VideoWriter::add_frame_rgba(const uint8_t* rgba) {
  if (fd_ < 0) throw Error("video " + path_ + ": add_frame after finish");
  const size_t bytes = static_cast<size_t>(width_) * height_ * 4;
  size_t done = 0;
  while (done < bytes) {
    const ssize_t n = send(fd_, rgba + done, bytes - done, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("ffmpeg stopped reading at frame " + std::to_string(frames_) + " (" + std::strerror(errno) + ")");
    }
    done += static_cast<size_t>(n);
  }
  ++frames_;
}

void VideoWriter::finish() {
  if (pid_ <= 0) throw Error("video " + path_ + ": finish called twice");
  shutdown(fd_, SHUT_WR);
  close(fd_);
  fd_ = -1;
  int status = 0;
  while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {}
  pid_ = -1;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string log = tail_of_file(log_path_, 600);
    std::remove(temp_path_.c_str());
    std::remove(log_path_.c_str());
    throw Error("video " + path_ + ": ffmpeg failed (" +
                (WIFEXITED(status) ? "exit code " + std::to_string(WEXITSTATUS(status))
                                   : "signal " + std::to_string(WTERMSIG(status))) +
                ")" + (log.empty() ? "" : ": " + log));
  }
  std::remove(log_path_.c_str());
  if (frames_ == 0) {
    std::remove(temp_path_.c_str());
    throw Error("video " + path_ + ": no frames were added");
  }
  if (std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(temp_path_.c_str());
    throw Error("video " + path_ + ": cannot rename " + temp_path_ + ": " + why);
  }
}

}  // namespace isc3
