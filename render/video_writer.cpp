// ffmpeg as a child process. Frames go through a socket pair rather than a pipe so that send() can use
// MSG_NOSIGNAL: if ffmpeg dies, we get EPIPE and a clear error instead of a process-ending SIGPIPE.
//
// The writer thread owns the sending: add_frame_rgba converts (or copies) a frame into a free buffer of
// a small ring and hands it over, so the next frame renders while ffmpeg reads this one. The thread never
// throws: a failed send leaves its errno in the queue and stops the thread, and the caller's next
// add_frame_rgba or finish turns it into isc3::Error with ffmpeg's message. The buffers are allocated once.
#include "render/video_writer.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "render/yuv.hpp"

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

// 0, or the errno of the send that failed.
int send_all(int fd, const uint8_t* data, size_t bytes) {
  size_t done = 0;
  while (done < bytes) {
    const ssize_t n = send(fd, data + done, bytes - done, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    done += static_cast<size_t>(n);
  }
  return 0;
}

// Waits for the child and returns its wait status; grace_ms >= 0: kills it (SIGKILL) if it has not
// ended after that long, and sets *killed.
int reap(pid_t pid, int grace_ms, bool* killed = nullptr) {
  int status = 0;
  if (killed) *killed = false;
  if (grace_ms >= 0) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(grace_ms);
    for (;;) {
      const pid_t r = waitpid(pid, &status, WNOHANG);
      if (r == pid || (r < 0 && errno != EINTR)) return status;
      if (std::chrono::steady_clock::now() >= deadline) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    kill(pid, SIGKILL);
    if (killed) *killed = true;
  }
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
  return status;
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status));
  return "status " + std::to_string(status);
}

// How long ffmpeg gets to end by itself once it stopped reading, and after SIGTERM, before SIGKILL.
constexpr int kGraceMs = 5000;

}  // namespace

// The frame buffers, and the writer thread when queue_frames > 0. Buffers head .. head + queued - 1
// (modulo their number) are full and belong to the writer until sent; the others belong to the caller.
struct VideoWriter::Queue {
  std::vector<std::vector<uint8_t>> buffers;
  size_t head = 0, queued = 0;
  bool closing = false;   // the writer ends once the queue is empty ...
  bool abandon = false;   // ... or right away
  int send_error = 0;     // the errno of the send that failed (the writer has ended) ...
  int64_t failed_frame = 0;  // ... and its frame
  int64_t sent = 0;
  std::mutex mutex;
  std::condition_variable to_writer, to_caller;
  std::thread writer;

  void run(int fd, size_t frame_bytes) {
    std::unique_lock lock(mutex);
    for (;;) {
      to_writer.wait(lock, [&] { return queued > 0 || closing; });
      if (abandon || queued == 0) return;
      const uint8_t* frame = buffers[head].data();
      lock.unlock();
      const int error = send_all(fd, frame, frame_bytes);
      lock.lock();
      if (error) {
        send_error = error;
        failed_frame = sent;
        to_caller.notify_all();
        return;
      }
      head = (head + 1) % buffers.size();
      --queued;
      ++sent;
      to_caller.notify_all();
    }
  }
};

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps, const VideoOptions& options)
    : path_(path), width_(width), height_(height), convert_(options.convert_to_yuv), bottom_up_(options.bottom_up),
      queue_(std::make_unique<Queue>()) {
  if (width <= 0 || height <= 0 || width % 2 || height % 2)
    throw Error("video " + path + ": size " + std::to_string(width) + "x" + std::to_string(height) +
                " must be positive and even (H.264 yuv420p)");
  if (!(fps > 0) || !std::isfinite(fps)) throw Error("video " + path + ": fps must be > 0, got " + format_fps(fps));
  if (options.crf < 0 || options.crf > 51) throw Error("video " + path + ": crf must be in 0..51");
  if (options.queue_frames < 0 || options.queue_frames > 16) throw Error("video " + path + ": queue_frames must be in 0..16");
  if (options.stall_timeout_ms < 1) throw Error("video " + path + ": stall_timeout_ms must be >= 1");
  stall_timeout_ms_ = options.stall_timeout_ms;
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) make_dirs(parent.string());
  temp_path_ = path + ".partial";
  log_path_ = path + ".ffmpeg.log";

  std::vector<std::string> args = {options.ffmpeg, "-hide_banner", "-loglevel", "error", "-y",
                                   "-f", "rawvideo", "-pix_fmt", convert_ ? "yuv420p" : "rgba",
                                   "-s", std::to_string(width) + "x" + std::to_string(height),
                                   "-r", format_fps(fps), "-i", "-"};
  if (options.bottom_up && !convert_) args.insert(args.end(), {"-vf", "vflip"});
  // The stream says how to show it (docs/render.md "Colour"): the BT.601 matrix and limited range of the
  // conversion (render/yuv.hpp and swscale's default alike), sRGB's primaries (BT.709) and transfer.
  args.insert(args.end(), {"-c:v", "libx264", "-preset", options.preset, "-crf", std::to_string(options.crf),
                           "-pix_fmt", "yuv420p", "-colorspace", "smpte170m", "-color_primaries", "bt709",
                           "-color_trc", "iec61966-2-1", "-color_range", "tv", "-movflags", "+faststart", "-f", "mp4",
                           temp_path_});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  int sockets[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sockets) != 0)
    throw Error("video " + path + ": socketpair failed: " + std::strerror(errno));
  const int send_buffer_bytes = 4 << 20;  // fewer context switches per frame; capped by the kernel
  setsockopt(sockets[0], SOL_SOCKET, SO_SNDBUF, &send_buffer_bytes, sizeof send_buffer_bytes);
  // A send that ffmpeg does not drain for stall_timeout_ms fails with EAGAIN (a stuck ffmpeg, not a hang).
  const timeval stall{.tv_sec = options.stall_timeout_ms / 1000, .tv_usec = (options.stall_timeout_ms % 1000) * 1000};
  setsockopt(sockets[0], SOL_SOCKET, SO_SNDTIMEO, &stall, sizeof stall);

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

  frame_bytes_ = convert_ ? yuv420p_bytes(width, height) : size_t(width) * height * 4;
  const int buffers = options.queue_frames > 0 ? options.queue_frames : convert_ ? 1 : 0;
  try {
    queue_->buffers.assign(size_t(buffers), std::vector<uint8_t>(frame_bytes_));
    if (options.queue_frames > 0) queue_->writer = std::thread(&Queue::run, queue_.get(), fd_, frame_bytes_);
  } catch (const std::exception& e) {  // std::bad_alloc, std::system_error
    stop_child();
    std::remove(log_path_.c_str());
    throw Error("video " + path + ": cannot set up the writer: " + e.what());
  }
}

VideoWriter::~VideoWriter() {
  stop_writer(false);
  if (pid_ > 0) {
    stop_child();
    std::remove(temp_path_.c_str());
    std::remove(log_path_.c_str());
  }
}

void VideoWriter::stop_writer(bool drain) {
  Queue& q = *queue_;
  if (!q.writer.joinable()) return;
  {
    std::lock_guard lock(q.mutex);
    q.closing = true;
    q.abandon = !drain;
  }
  q.to_writer.notify_all();
  if (!drain && fd_ >= 0) shutdown(fd_, SHUT_WR);  // ends a send that waits for ffmpeg to read (EPIPE)
  q.writer.join();
}

void VideoWriter::stop_child() {
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    reap(pid_, kGraceMs);
  }
  pid_ = -1;
}

void VideoWriter::fail(const std::string& what) {
  stop_writer(false);
  // Let ffmpeg finish writing its complaint before reading it.
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
  const int status = pid_ > 0 ? reap(pid_, kGraceMs) : 0;
  const bool waited = pid_ > 0;
  pid_ = -1;
  const std::string log = tail_of_file(log_path_, 600);
  std::remove(temp_path_.c_str());
  std::remove(log_path_.c_str());
  throw Error("video " + path_ + ": " + what + (waited ? ", ffmpeg ended with " + describe_status(status) : "") +
              (log.empty() ? "" : "; ffmpeg said: " + log));
}

void VideoWriter::fail_on_send_error(int error, int64_t frame) {
  if (error == EAGAIN || error == EWOULDBLOCK)
    fail("ffmpeg read nothing of frame " + std::to_string(frame) + " for " + std::to_string(stall_timeout_ms_) +
         " ms (stall_timeout_ms) and was stopped");
  fail("ffmpeg stopped reading at frame " + std::to_string(frame) + " (" + std::strerror(error) + ")");
}

void VideoWriter::add_frame_rgba(const uint8_t* rgba) {
  if (fd_ < 0) throw Error("video " + path_ + ": add_frame after finish");
  Queue& q = *queue_;
  if (!q.writer.joinable()) {  // queue_frames = 0: this thread sends
    const uint8_t* frame = rgba;
    if (convert_) {
      rgba_to_yuv420p(rgba, width_, height_, bottom_up_, q.buffers[0].data());
      frame = q.buffers[0].data();
    }
    if (const int error = send_all(fd_, frame, frame_bytes_)) fail_on_send_error(error, frames_);
    ++frames_;
    return;
  }
  uint8_t* buffer = nullptr;
  {
    std::unique_lock lock(q.mutex);
    q.to_caller.wait(lock, [&] { return q.queued < q.buffers.size() || q.send_error; });
    if (q.send_error) {
      const int error = q.send_error;
      const int64_t frame = q.failed_frame;
      lock.unlock();
      fail_on_send_error(error, frame);
    }
    buffer = q.buffers[(q.head + q.queued) % q.buffers.size()].data();
  }
  if (convert_) rgba_to_yuv420p(rgba, width_, height_, bottom_up_, buffer);
  else std::memcpy(buffer, rgba, frame_bytes_);
  {
    std::lock_guard lock(q.mutex);
    ++q.queued;
  }
  q.to_writer.notify_one();
  ++frames_;
}

void VideoWriter::finish() {
  if (pid_ <= 0) throw Error("video " + path_ + ": finish called twice");
  stop_writer(true);
  if (queue_->send_error) fail_on_send_error(queue_->send_error, queue_->failed_frame);
  shutdown(fd_, SHUT_WR);
  close(fd_);
  fd_ = -1;
  bool killed = false;
  const int status = reap(pid_, stall_timeout_ms_, &killed);
  pid_ = -1;
  if (killed) {
    std::remove(temp_path_.c_str());
    std::remove(log_path_.c_str());
    throw Error("video " + path_ + ": ffmpeg did not end within " + std::to_string(stall_timeout_ms_) +
                " ms (stall_timeout_ms) after the last frame and was killed");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string log = tail_of_file(log_path_, 600);
    std::remove(temp_path_.c_str());
    std::remove(log_path_.c_str());
    throw Error("video " + path_ + ": ffmpeg failed (" + describe_status(status) + ")" + (log.empty() ? "" : ": " + log));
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
