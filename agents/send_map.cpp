#include "agents/send_map.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include "agents/policy_models.hpp"
#include "agents/soft_send.hpp"
#include "core/error.hpp"
#include "core/signal.hpp"

namespace isc3 {

double SendMap::threshold_mm(size_t i_m, size_t i_tau) const {
  const size_t n = e_skip_mm.size();
  size_t first = n;
  for (size_t i = 0; i < n; ++i)
    if (send(i_m, i_tau, i)) {
      first = i;
      break;
    }
  if (first == n) return -1;
  for (size_t i = first; i < n; ++i)
    if (!send(i_m, i_tau, i)) return std::numeric_limits<double>::quiet_NaN();
  return e_skip_mm[first];
}

SendMap send_map(UpdatePolicy& policy, double psnr_db, double range_sq_mm2, const std::vector<double>& m,
                 const std::vector<int>& tau, const std::vector<double>& e_skip_mm) {
  if (m.empty() || tau.empty()) throw Error("send map: the m and tau grids must not be empty");
  for (int t : tau)
    if (t < 0) throw Error("send map: tau " + std::to_string(t) + " is negative (slots since the last send)");
  SendMap map;
  map.psnr_db = psnr_db;
  map.mirror = policy.needs_rx_mirror();
  map.m = m;
  map.tau = tau;
  map.e_skip_mm = map.mirror ? e_skip_mm : std::vector<double>{0.0};
  if (map.e_skip_mm.empty()) throw Error("send map: the policy reads the Rx copy; the e_skip grid must not be empty");
  const double s2 = sigma2_from_psnr(psnr_db, range_sq_mm2);
  auto* net = dynamic_cast<NetUpdatePolicy*>(&policy);
  const SoftSend soft(net ? net->send_temperature() : 0.0);
  TxView tx;
  tx.sigma2_mm2 = s2;
  tx.has_rx_mirror = map.mirror;
  for (double mi : map.m)
    for (int t : map.tau)
      for (double e : map.e_skip_mm) {
        tx.x_hat_b_mm = Eigen::Vector3d(e, 0, 0);  // the copy's skip value at the origin
        policy.reset();
        const UpdateObs obs(mi, double(t), s2);
        map.sends.push_back(uint8_t(policy.act(obs, tx) != 0));
        if (soft.temperature() > 0) map.probability.push_back(soft.probability(net->preference(obs, tx)));
      }
  return map;
}

std::string send_map_table(const SendMap& map) {
  std::string out;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f", map.psnr_db);
  const bool soft = !map.mirror && !map.probability.empty();
  out += map.mirror ? "threshold on the expected skip error (mm) at " : soft ? "send probability at " : "send (S) or skip (.) at ";
  out += buf;
  out += " dB, m by tau (slots since the last send)\n\n| m \\ tau |";
  for (int t : map.tau) {
    std::snprintf(buf, sizeof buf, " %d |", t);
    out += buf;
  }
  out += "\n|---|";
  for (size_t i = 0; i < map.tau.size(); ++i) out += "---|";
  out += "\n";
  for (size_t im = 0; im < map.m.size(); ++im) {
    std::snprintf(buf, sizeof buf, "| %+.2f |", map.m[im]);
    out += buf;
    for (size_t it = 0; it < map.tau.size(); ++it) {
      if (soft) {
        std::snprintf(buf, sizeof buf, " %.2f |", map.probability[im * map.tau.size() + it]);
        out += buf;
        continue;
      }
      if (!map.mirror) {
        out += map.send(im, it) ? " S |" : " . |";
        continue;
      }
      const double th = map.threshold_mm(im, it);
      if (std::isnan(th)) {
        out += " not monotone |";
      } else if (th < 0) {
        out += " never |";
      } else {
        std::snprintf(buf, sizeof buf, " %g |", th);
        out += buf;
      }
    }
    out += "\n";
  }
  return out;
}

}  // namespace isc3
