#include "render/trail_recorder.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace isc3 {

void TrailRecorder::enable(double trail_s, double slot_hz, int num_q) {
  if (!(trail_s > 0) || !(slot_hz > 0) || num_q < 0)
    throw Error("TrailRecorder: trail_s and slot_hz must be positive, num_q >= 0");
  const auto n = static_cast<size_t>(std::max(1.0, std::round(trail_s * slot_hz)));
  pen_.assign(n, Eigen::Vector3d::Zero());
  hand_.assign(n, Eigen::Vector3d::Zero());
  q_.assign(n, Eigen::VectorXd::Zero(num_q));
  sent_.assign(n, 0);
  predicted_.assign(n, 0);
  error_.assign(n, 0.0);
  next_ = count_ = 0;
}

void TrailRecorder::record(const Eigen::Vector3d& pen_mm, const Eigen::Vector3d& hand_mm, const Eigen::VectorXd& q,
                           bool sent, bool predicted, double error_mm, double psnr_db) {
  if (!enabled()) return;
  if (q.size() != q_[next_].size()) throw Error("TrailRecorder: " + std::to_string(q.size()) + " joints, enabled for " +
                                                std::to_string(q_[next_].size()));
  pen_[next_] = pen_mm;
  hand_[next_] = hand_mm;
  q_[next_] = q;  // same size: no allocation
  sent_[next_] = sent;
  predicted_[next_] = predicted;
  error_[next_] = error_mm;
  psnr_db_ = psnr_db;
  next_ = (next_ + 1) % pen_.size();
  count_ = std::min(count_ + 1, pen_.size());
}

SlotSeries TrailRecorder::series() const {
  SlotSeries s;
  const size_t cap = pen_.size();
  for (size_t j = 0; j < count_; ++j) {
    const size_t i = (next_ + cap - count_ + j) % cap;
    s.pen_mm.push_back(pen_[i]);
    s.hand_mm.push_back(hand_[i]);
    s.q.push_back(q_[i]);
    s.sent.push_back(sent_[i]);
    s.predicted.push_back(predicted_[i]);
    s.error_mm.push_back(error_[i]);
  }
  s.psnr_db = {psnr_db_};
  return s;
}

}  // namespace isc3
