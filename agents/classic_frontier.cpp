#include "agents/classic_frontier.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <toml++/toml.h>

#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/signal.hpp"

namespace isc3 {

namespace {

std::string where(const std::string& path, const toml::node& n, const std::string& key) {
  return path + ":" + std::to_string(n.source().begin.line) + ": " + key;
}

std::vector<double> numbers(const std::string& path, const toml::node& n, const std::string& key) {
  const toml::array* a = n.as_array();
  if (!a) throw Error(where(path, n, key) + " must be an array of numbers");
  std::vector<double> out;
  for (const auto& e : *a) {
    const auto v = e.value<double>();
    if (!v || !std::isfinite(*v)) throw Error(where(path, e, key) + " must hold numbers");
    out.push_back(*v);
  }
  return out;
}

std::vector<std::string> words(const std::string& path, const toml::node& n, const std::string& key,
                               const std::vector<std::string>& allowed) {
  const toml::array* a = n.as_array();
  if (!a) throw Error(where(path, n, key) + " must be an array of strings");
  std::vector<std::string> out;
  for (const auto& e : *a) {
    const auto v = e.value<std::string>();
    if (!v || std::find(allowed.begin(), allowed.end(), *v) == allowed.end()) throw Error(where(path, e, key) + " must hold \"" + allowed[0] + "\" or \"" + allowed[1] + "\"");
    out.push_back(*v);
  }
  return out;
}

double number(const std::string& path, const toml::node& n, const std::string& key, double lo, double hi) {
  const auto v = n.value<double>();
  if (!v || !(*v >= lo && *v <= hi))
    throw Error(where(path, n, key) + " must be a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return *v;
}

}  // namespace

ClassicRecipe read_classic_recipe(const std::string& path) {
  toml::table t;
  try {
    t = toml::parse(read_file(path, size_t(1) << 16), path);
  } catch (const toml::parse_error& e) {
    throw Error(path + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  ClassicRecipe r;
  std::vector<double> psnr, rate, thr, accel;
  std::vector<std::string> tx, rx;
  bool has_delay = false, has_loss = false;
  for (const auto& [k, v] : t) {
    const std::string key(k.str());
    if (key == "base") {
      if (v.value<std::string>() != std::optional<std::string>("classic")) throw Error(where(path, v, key) + " must be \"classic\"");
    } else if (key == "target_dc") {
      r.target_dc = number(path, v, key, 0.0, 1.0);
    } else if (key == "psnr_db") {
      psnr = numbers(path, v, key);
      for (size_t i = 1; i < psnr.size(); ++i)
        if (!(psnr[i] > psnr[i - 1])) throw Error(where(path, v, key) + " must be increasing");
    } else if (key == "tx") {
      tx = words(path, v, key, {"periodic", "event"});
    } else if (key == "receiver") {
      rx = words(path, v, key, {"sfr", "kalman"});
    } else if (key == "rate") {
      rate = numbers(path, v, key);
    } else if (key == "thr_mm") {
      thr = numbers(path, v, key);
    } else if (key == "accel") {
      accel = numbers(path, v, key);
    } else if (key == "feedback_delay_slots") {
      r.feedback_delay_slots = int64_t(number(path, v, key, 0, 1000));
      if (double(r.feedback_delay_slots) != *v.value<double>()) throw Error(where(path, v, key) + " must be a whole number of slots");
      has_delay = true;
    } else if (key == "feedback_loss_p") {
      r.feedback_loss_p = number(path, v, key, 0.0, 1.0);
      has_loss = true;
    } else if (key == "schedule") {
      if (!v.is_boolean()) throw Error(where(path, v, key) + " must be true or false");
      r.schedule = *v.value<bool>();
    } else {
      throw Error(where(path, v, key) +
                  ": unknown key (known: base, target_dc, psnr_db, tx, rate, thr_mm, receiver, accel, "
                  "feedback_delay_slots, feedback_loss_p, schedule)");
    }
  }
  if (psnr.empty()) throw Error(path + ": psnr_db is missing or empty");
  if (has_delay != has_loss) throw Error(path + ": give feedback_delay_slots and feedback_loss_p together (the feedback link)");
  r.feedback = has_delay;
  const std::map<std::string, size_t> sizes = {{"tx", tx.size()}, {"rate", rate.size()}, {"thr_mm", thr.size()},
                                               {"receiver", rx.size()}, {"accel", accel.size()}};
  for (const auto& [key, n] : sizes)
    if (n != psnr.size())
      throw Error(path + ": " + key + " has " + std::to_string(n) + " entries for " + std::to_string(psnr.size()) + " PSNRs");
  for (size_t i = 0; i < psnr.size(); ++i) {
    ClassicRow row{psnr[i], tx[i] == "event", rate[i], thr[i], rx[i] == "sfr", accel[i]};
    const std::string at = path + ": the row at " + std::to_string(psnr[i]) + " dB: ";
    if (!row.event && !(row.rate > 0 && row.rate <= 1)) throw Error(at + "rate must be in (0, 1]");
    if (row.event && !(row.thr_mm >= 0 && row.thr_mm <= 1e4)) throw Error(at + "thr_mm must be in [0, 10000]");
    if (row.event && !r.feedback) throw Error(at + "an event trigger needs the feedback link (feedback_delay_slots)");
    if (!row.sfr && !(row.accel > 0 && row.accel <= 1e3)) throw Error(at + "accel must be in (0, 1000] mm/slot^2");
    r.rows.push_back(row);
  }
  return r;
}

size_t PsnrRows::at_sigma2(double sigma2_mm2) const {
  const double p = psnr_from_sigma2(sigma2_mm2, range_sq_);
  size_t best = 0;
  for (size_t i = 1; i < psnr_.size(); ++i)
    if (std::abs(psnr_[i] - p) < std::abs(psnr_[best] - p)) best = i;
  return best;
}

int ClassicTx::act(const UpdateObs& obs, const TxView& tx) {
  const ClassicRow& r = rows_[at_.at_sigma2(tx.sigma2_mm2)];
  if (!r.event) return PeriodicSend(r.rate).act(obs, tx);
  if (!tx.has_rx_mirror) throw Error("classic: the event trigger needs the Tx's copy of the Rx");
  return (tx.x_hat_b_mm - tx.rx_skip_mm).norm() > r.thr_mm ? 1 : 0;
}

bool ClassicTx::needs_rx_mirror() const {
  for (const auto& r : rows_)
    if (r.event) return true;
  return false;
}

PsnrSwitchReceiver::PsnrSwitchReceiver(std::vector<std::unique_ptr<Receiver>> kinds, std::vector<size_t> kind_of_row,
                                       PsnrRows at)
    : kinds_(std::move(kinds)), kind_of_row_(std::move(kind_of_row)), at_(std::move(at)) {
  for (size_t k : kind_of_row_)
    if (k >= kinds_.size()) throw Error("psnr_switch: a row names receiver " + std::to_string(k) + " of " + std::to_string(kinds_.size()));
}

void PsnrSwitchReceiver::reset(const Eigen::Vector3d& x0_mm) {
  for (auto& k : kinds_) k->reset(x0_mm);
  active_ = kind_of_row_.empty() ? 0 : kind_of_row_[0];
  last_ = x0_mm;
}

Eigen::Vector3d PsnrSwitchReceiver::step(const std::optional<Eigen::Vector3d>& received_mm, double sigma2_mm2) {
  const size_t k = kind_of_row_[at_.at_sigma2(sigma2_mm2)];
  if (k != active_) {
    kinds_[k]->reset(last_);
    active_ = k;
  }
  last_ = kinds_[active_]->step(received_mm, sigma2_mm2);
  return last_;
}

std::unique_ptr<Receiver> PsnrSwitchReceiver::clone() const {
  std::vector<std::unique_ptr<Receiver>> kinds;
  for (const auto& k : kinds_) kinds.push_back(k->clone());
  auto c = std::make_unique<PsnrSwitchReceiver>(std::move(kinds), kind_of_row_, at_);
  c->active_ = active_;
  c->last_ = last_;
  return c;
}

}  // namespace isc3
