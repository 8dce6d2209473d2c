#include "core/signal.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace isc3 {

TouchToPanda::TouchToPanda(const Vec3& tlo, const Vec3& thi, const Vec3& plo, const Vec3& phi)
    : touch_lo_(tlo), panda_lo_(plo), panda_hi_(phi) {
  for (int i = 0; i < 3; ++i)
    if (!(thi[i] > tlo[i]) || !(phi[i] > plo[i])) throw Error("TouchToPanda: box corners must satisfy lo < hi on every axis");
  scale_ = (phi - plo).cwiseQuotient(thi - tlo);
}

TouchToPanda::TouchToPanda(const SpacesConfig& s)
    : TouchToPanda(to_vec(s.touch_lo_mm), to_vec(s.touch_hi_mm), to_vec(s.panda_lo_mm), to_vec(s.panda_hi_mm)) {}

double panda_range_sq_mm2(const SpacesConfig& s) { return (to_vec(s.panda_hi_mm) - to_vec(s.panda_lo_mm)).squaredNorm(); }

double sigma2_from_psnr(double psnr_db, double range_sq) { return range_sq / std::pow(10.0, psnr_db / 10.0); }
double psnr_from_sigma2(double sigma2, double range_sq) { return 10.0 * std::log10(range_sq / sigma2); }
double channel_sigma2(double total, double sigma_s) { return std::max(0.0, total - sigma_s * sigma_s); }

double packet_noise_factor(const ChannelConfig& cfg, double d) {
  if (!(d >= 0.0 && d <= 1.0)) throw Error("channel: committed duty cycle " + std::to_string(d) + " outside [0, 1]");
  if (cfg.power_model == "per_packet") return 1.0;
  if (cfg.power_model != "average")
    throw Error("channel.power_model = \"" + cfg.power_model + "\" is not one of: per_packet, average");
  return std::max(d, std::pow(10.0, -cfg.peak_to_average_db / 10.0));
}

double delivered_sigma2(double total, double sigma_s, double f) {
  return f == 1.0 ? total : total - (1.0 - f) * channel_sigma2(total, sigma_s);
}

double budget_excess(const ChannelConfig& cfg, double d, double dc) {
  if (cfg.power_model == "per_packet") return 0.0;
  return std::max(0.0, dc / packet_noise_factor(cfg, d) - 1.0);
}

double snr_gain_db(double f) { return 10.0 * std::log10(1.0 / f); }

double huber(double e, double dl) { return e < dl ? 0.5 * e * e : dl * e - 0.5 * dl * dl; }

UpdateReward::UpdateReward(double dl, double du)
    : delta_l(dl), delta_u(du), c1(0.5 * dl * dl), c2((du - 0.5 * dl) / (du - dl)) {
  if (!(du > dl) || !(dl > 0)) throw Error("UpdateReward: need 0 < delta_l < delta_u");
}

double UpdateReward::operator()(int a, double e) const {
  const double v = huber(e, delta_l);
  return a ? -v : c2 * (c1 - v);
}

Channel::Channel(const ChannelConfig& cfg, double sigma_mm, Rng rng, double committed_dc)
    : cfg_(cfg),
      sigma_mm_(sigma_mm * std::sqrt(packet_noise_factor(cfg, committed_dc))),
      rng_(rng),
      in_flight_(static_cast<size_t>(std::max<int64_t>(cfg.delay_slots, 0)) + 1) {}

bool Channel::drop() {
  if (cfg_.loss_model == "bernoulli") return rng_.bernoulli(cfg_.loss_p);
  if (cfg_.loss_model == "gilbert_elliott") {
    // State transition first, then a loss draw in the new state (one draw pair per slot sent).
    const bool lost = rng_.bernoulli(bad_ ? cfg_.ge_loss_bad : cfg_.ge_loss_good);
    return lost;
  }
  return false;
}

std::optional<Channel::Packet> Channel::step(bool send, const Vec3& x) {
  // The Gilbert-Elliott chain advances every slot, whether or not anything is sent.
  if (cfg_.loss_model == "gilbert_elliott") bad_ = bad_ ? !rng_.bernoulli(cfg_.ge_p_bad_to_good) : rng_.bernoulli(cfg_.ge_p_good_to_bad);
  if (send) {
    const Vec3 noise(rng_.normal(), rng_.normal(), rng_.normal());
    Packet p{x + sigma_mm_ * noise, slot_};
    if (drop()) ++lost_;
    else {
      // Packets sent in the last delay_slots slots are under way, and this one: never more than the ring holds.
      if (in_flight_count_ == in_flight_.size()) throw Error("Channel: more packets in flight than the delay allows");
      in_flight_[(in_flight_head_ + in_flight_count_) % in_flight_.size()] = {slot_ + cfg_.delay_slots, p};
      ++in_flight_count_;
    }
  }
  std::optional<Packet> out;
  while (in_flight_count_ > 0 && in_flight_[in_flight_head_].first <= slot_) {
    out = in_flight_[in_flight_head_].second;  // with a constant delay at most one arrives per slot
    in_flight_head_ = (in_flight_head_ + 1) % in_flight_.size();
    --in_flight_count_;
  }
  ++slot_;
  return out;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = (q / 100.0) * double(v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  const double f = pos - double(i);
  if (i + 1 >= v.size()) return v.back();
  return v[i] + f * (v[i + 1] - v[i]);
}

ErrorStats error_stats(std::vector<double> e) {
  ErrorStats s;
  s.n = static_cast<int64_t>(e.size());
  if (e.empty()) return s;
  double sum = 0;
  for (double x : e) sum += x;
  s.mean = sum / double(e.size());
  s.max = *std::max_element(e.begin(), e.end());
  s.p95 = percentile(std::move(e), 95.0);
  return s;
}

}  // namespace isc3
