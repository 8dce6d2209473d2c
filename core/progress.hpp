#pragma once
// A progress line for long work: "label  done/total  rate/s  ETA". Shown on a terminal (stdout is a
// tty) or when forced (--progress or ISC3_PROGRESS=1); written to stderr, at most 5 times a second.
#include <chrono>
#include <cstdint>
#include <string>

namespace isc3 {

class Progress {
 public:
  Progress(std::string label, int64_t total, std::string unit = "", bool force = false);
  ~Progress();
  void update(int64_t done, const std::string& extra = "");
  void finish(const std::string& extra = "");
  bool enabled() const { return enabled_; }
  static void set_forced(bool on);  // process-wide, set by the CLI's --progress

 private:
  void draw(int64_t done, const std::string& extra, bool final);
  std::string label_, unit_;
  int64_t total_;
  bool enabled_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace isc3
