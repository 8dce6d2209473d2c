#include "core/progress.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace isc3 {
namespace {
std::atomic<bool> g_forced{false};

std::string fmt_time(double s) {
  if (!(s >= 0) || s > 1e7) return "--:--";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}
}  // namespace

void Progress::set_forced(bool on) { g_forced = on; }

Progress::Progress(std::string label, int64_t total, std::string unit, bool force)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total) {
  const char* env = std::getenv("ISC3_PROGRESS");
  const bool env_on = env && std::strcmp(env, "0") != 0 && *env;
  enabled_ = force || g_forced || env_on || isatty(STDOUT_FILENO);
  start_ = last_ = std::chrono::steady_clock::now();
}

Progress::~Progress() {
  if (enabled_ && !finished_) std::fputc('\n', stderr);
}

void Progress::update(int64_t done, const std::string& extra) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ < std::chrono::milliseconds(200) && done < total_) return;
  last_ = now;
  draw(done, extra, false);
}

void Progress::finish(const std::string& extra) {
  if (!enabled_ || finished_) return;
  draw(total_, extra, true);
  finished_ = true;
}

void Progress::draw(int64_t done, const std::string& extra, bool final) {
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = el > 0 ? double(done) / el : 0.0;
  const double left = rate > 0 ? double(total_ - done) / rate : -1;
  const bool tty = isatty(STDERR_FILENO);
  std::fprintf(stderr, "%s%s  %lld/%lld %s  %.1f/s  %s %s%s%s", tty ? "\r\033[K" : "", label_.c_str(),
               static_cast<long long>(done), static_cast<long long>(total_), unit_.c_str(), rate,
               final ? "took" : "ETA", fmt_time(final ? el : left).c_str(), extra.empty() ? "" : "  ", extra.c_str());
  if (final || !tty) std::fputc('\n', stderr);
  std::fflush(stderr);
}

}  // namespace isc3
