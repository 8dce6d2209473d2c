#include "agents/send_cost.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "agents/replay_buffer.hpp"
#include "core/error.hpp"
#include "core/signal.hpp"

namespace isc3 {

SendCost::SendCost(double target_dc, double step, double psnr_lo_db, double psnr_hi_db, int knots, double range_sq_mm2,
                   Kind kind)
    : target_(target_dc), step_(step), range_sq_(range_sq_mm2), kind_(kind) {
  if (!(target_dc > 0 && target_dc <= 1)) throw Error("send cost: target duty cycle " + std::to_string(target_dc) + " outside (0, 1]");
  if (!(step > 0)) throw Error("send cost: dual step " + std::to_string(step) + " must be > 0");
  if (!(psnr_hi_db > psnr_lo_db)) throw Error("send cost: PSNR range [" + std::to_string(psnr_lo_db) + ", " + std::to_string(psnr_hi_db) + "] is empty");
  if (knots < 2) throw Error("send cost: " + std::to_string(knots) + " knots, need at least 2");
  if (!(range_sq_mm2 > 0)) throw Error("send cost: signal range must be > 0");
  for (int k = 0; k < knots; ++k) knots_db_.push_back(psnr_lo_db + (psnr_hi_db - psnr_lo_db) * k / (knots - 1));
  lambda_.assign(size_t(knots), 0.0);
}

double SendCost::psnr_of_feature(double f) const { return psnr_from_sigma2(denormalise_sigma2(f), range_sq_); }

void SendCost::bracket(double psnr, int* lo, double* w_hi) const {
  const int n = int(knots_db_.size());
  if (!(psnr > knots_db_.front())) {  // also NaN: the lowest knot
    *lo = 0;
    *w_hi = 0;
    return;
  }
  if (psnr >= knots_db_.back()) {
    *lo = n - 2;
    *w_hi = 1;
    return;
  }
  const double x = (psnr - knots_db_.front()) / (knots_db_[1] - knots_db_[0]);
  *lo = std::min(int(x), n - 2);
  *w_hi = x - *lo;
}

double SendCost::at_psnr(double psnr) const {
  int lo;
  double w;
  bracket(psnr, &lo, &w);
  return (1 - w) * lambda_[size_t(lo)] + w * lambda_[size_t(lo) + 1];
}

void SendCost::observe(double psnr, double dc) {
  int lo;
  double w;
  bracket(psnr, &lo, &w);
  const double g = step_ * (dc - target_);
  for (auto [i, wi] : {std::pair{lo, 1 - w}, std::pair{lo + 1, w}})
    lambda_[size_t(i)] = std::clamp(lambda_[size_t(i)] + wi * g, min_cost(), kMaxCost);
}

void SendCost::penalise(Batch& b) const {
  for (Eigen::Index j = 0; j < b.r_update.size(); ++j)
    if (b.a[j]) b.r_update[j] -= float(at_feature(b.su(2, j)));
}

void SendCost::set_costs(const std::vector<double>& costs) {
  if (costs.size() != lambda_.size())
    throw Error("send cost: " + std::to_string(costs.size()) + " costs, expected one per knot (" + std::to_string(lambda_.size()) + ")");
  for (double c : costs)
    if (!(c >= min_cost() && c <= kMaxCost))
      throw Error("send cost: cost " + std::to_string(c) + " outside [" + std::to_string(min_cost()) + ", " + std::to_string(kMaxCost) + "]");
  lambda_ = costs;
}

double greedy_duty_cycle(long slots, long warmup, long greedy, long greedy_sends) {
  if (greedy <= 0 || slots <= 0) return -1;
  return (double(warmup) + double(slots - warmup) * double(greedy_sends) / double(greedy)) / double(slots);
}

}  // namespace isc3
