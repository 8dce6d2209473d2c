#pragma once
// The signal chain of one slot (docs/spec.md §2-4): Touch -> Panda mapping, sensing and channel noise,
// packet loss and delay, the Huber error, the update reward and the evaluation metrics.
// Positions here are in millimetres (Panda space unless a name says touch).
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/config.hpp"
#include "core/rng.hpp"

namespace isc3 {

using Vec3 = Eigen::Vector3d;

inline Vec3 to_vec(const Vec3d& a) { return Vec3(a[0], a[1], a[2]); }

// Per-axis linear map of the Touch box onto the Panda box (paper eq. touch2panda).
class TouchToPanda {
 public:
  TouchToPanda(const Vec3& touch_lo, const Vec3& touch_hi, const Vec3& panda_lo, const Vec3& panda_hi);
  explicit TouchToPanda(const SpacesConfig& s);
  Vec3 map(const Vec3& touch_mm) const { return panda_lo_ + scale_.cwiseProduct(touch_mm - touch_lo_); }
  Vec3 unmap(const Vec3& panda_mm) const { return touch_lo_ + (panda_mm - panda_lo_).cwiseQuotient(scale_); }
  const Vec3& scale() const { return scale_; }  // Panda mm per Touch mm, per axis
  const Vec3& panda_lo() const { return panda_lo_; }
  const Vec3& panda_hi() const { return panda_hi_; }

 private:
  Vec3 touch_lo_, panda_lo_, panda_hi_, scale_;
};

// ||x_b,u - x_b,l||^2 of the Panda box (480 000 mm^2 for the default box).
double panda_range_sq_mm2(const SpacesConfig& s);
// Per-axis total noise variance sigma^2 (mm^2) for a PSNR: sigma^2 = range^2 / 10^(PSNR/10).
double sigma2_from_psnr(double psnr_db, double range_sq_mm2 = 480000.0);
double psnr_from_sigma2(double sigma2_mm2, double range_sq_mm2 = 480000.0);
// The channel's share: sigma_c^2 = sigma^2 - sigma_s^2 (never negative).
double channel_sigma2(double total_sigma2_mm2, double sigma_s_mm);

// The transmit-power model of [channel] (docs/env.md "The energy view"). A packet's channel noise
// variance is sigma_c^2 times packet_noise_factor: 1 under per_packet; under average, with the duty
// cycle d committed to before the episode, max(d, 10^(-peak_to_average_db/10)) (the packet is sent with
// the power P/d, at most the peak). d outside [0, 1] is an Error.
double packet_noise_factor(const ChannelConfig& cfg, double committed_dc);
// The per-axis noise variance of a delivered packet, sensing included: sigma^2 - (1 - f) sigma_c^2
// (exactly sigma^2 when f = 1).
double delivered_sigma2(double total_sigma2_mm2, double sigma_s_mm, double noise_factor);
// The energy the Tx spends beyond its budget over an episode with duty cycle dc after committing to d,
// as a fraction of the budget: max(0, dc / max(d, floor) - 1) (0 under per_packet).
double budget_excess(const ChannelConfig& cfg, double committed_dc, double dc);
// 10 lg(1 / f): how much a packet's channel SNR rises over the per-packet view (dB).
double snr_gain_db(double noise_factor);

// Huber error v(e) with threshold delta_l (paper eq. error).
double huber(double e, double delta_l);
// Update-agent reward (paper eq. reward): -v if sent, c2 (c1 - v) if not.
struct UpdateReward {
  double delta_l, delta_u, c1, c2;
  UpdateReward(double delta_l_mm, double delta_u_mm);
  explicit UpdateReward(const RewardConfig& r) : UpdateReward(r.delta_l_mm, r.delta_u_mm) {}
  double operator()(int a, double e) const;
};

// The link from Tx to Rx: AWGN, optional Bernoulli or Gilbert-Elliott losses, constant delay.
// Each slot: send(a, x) with what the Tx decided; returns what reaches the Rx in this slot, if anything.
class Channel {
 public:
  struct Packet {
    Vec3 value_mm;     // x_r = x̂_b + ε_c
    int64_t sent_slot; // slot the Tx sent it in
  };
  // channel_sigma_mm: sigma_c of the PSNR; a packet's noise std is sigma_c * sqrt(packet_noise_factor(cfg,
  // committed_dc)), so under the average power model a duty cycle d committed to buys every packet sent
  // a lower noise.
  Channel(const ChannelConfig& cfg, double channel_sigma_mm, Rng rng, double committed_dc = 1.0);
  std::optional<Packet> step(bool send, const Vec3& x_hat_b_mm);
  int64_t lost() const { return lost_; }  // packets dropped so far
  double sigma_mm() const { return sigma_mm_; }  // the noise std per axis of a packet sent

 private:
  bool drop();
  ChannelConfig cfg_;
  double sigma_mm_;
  Rng rng_;
  bool bad_ = false;
  int64_t slot_ = 0;
  int64_t lost_ = 0;
  // Packets under way, (arrival slot, packet), oldest at in_flight_head_: a ring of delay_slots + 1 entries,
  // as many as a constant delay can have in flight at once, so a slot allocates nothing.
  std::vector<std::pair<int64_t, Packet>> in_flight_;
  size_t in_flight_head_ = 0, in_flight_count_ = 0;
};

// Sensing: x̂ = x + ε_s, ε_s ~ N(0, σ_s² I) (Touch mm).
inline Vec3 sense(const Vec3& x_touch_mm, double sigma_s_mm, Rng& rng) {
  return x_touch_mm + sigma_s_mm * Vec3(rng.normal(), rng.normal(), rng.normal());
}

// Summary of an error sequence (mm). p95 interpolates linearly between order statistics
// (numpy's default "linear" method).
struct ErrorStats {
  double mean = 0, p95 = 0, max = 0;
  int64_t n = 0;
};
ErrorStats error_stats(std::vector<double> errors_mm);
double percentile(std::vector<double> v, double q);  // q in [0, 100]

// DC = #(a=1) / #slots, with and without the warm-up slots.
struct DutyCycle {
  int64_t sent = 0, slots = 0, sent_after_warmup = 0, slots_after_warmup = 0;
  void add(int a, bool warmup) {
    sent += a;
    ++slots;
    if (!warmup) {
      sent_after_warmup += a;
      ++slots_after_warmup;
    }
  }
  double dc() const { return slots ? double(sent) / double(slots) : 0.0; }
  double dc_after_warmup() const { return slots_after_warmup ? double(sent_after_warmup) / double(slots_after_warmup) : 0.0; }
};

}  // namespace isc3
