#pragma once
// The last few seconds of a run, for drawing trails behind a live environment: a ring of slots
// whose storage is allocated once, at enable(). Until enable() is called, record() does nothing.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "render/trajectory_video.hpp"

namespace isc3 {

class TrailRecorder {
 public:
  // Starts recording: keeps round(trail_s * slot_hz) slots (at least 1) of num_q joints each.
  void enable(double trail_s, double slot_hz, int num_q);
  bool enabled() const { return !pen_.empty(); }
  // Forgets the recorded slots (a new episode); the storage stays.
  void clear() { count_ = 0; }
  size_t size() const { return count_; }
  // One slot: the sensed pen and the hand (Panda-space mm), the joints (rad), whether the Tx sent
  // and whether the Rx predicted, the error (mm) and the PSNR (dB). No allocation.
  void record(const Eigen::Vector3d& pen_mm, const Eigen::Vector3d& hand_mm, const Eigen::VectorXd& q, bool sent,
              bool predicted, double error_mm, double psnr_db);
  // The recorded slots, oldest first.
  SlotSeries series() const;

 private:
  std::vector<Eigen::Vector3d> pen_, hand_;
  std::vector<Eigen::VectorXd> q_;
  std::vector<uint8_t> sent_, predicted_;
  std::vector<double> error_;
  double psnr_db_ = 0;
  size_t next_ = 0, count_ = 0;
};

}  // namespace isc3
