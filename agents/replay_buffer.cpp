#include "agents/replay_buffer.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"

namespace isc3 {

double normalise_sigma2(double sigma2_mm2) { return (std::log10(std::max(sigma2_mm2, 1e-6)) - 2.68) / 2.0; }

UpdateObsF normalise_update_obs(const UpdateObs& o, const ObsScale& s) {
  return {float(std::clamp(o[0], -10.0, 10.0)), float(std::min(o[1] / s.tau_slots, 10.0)),
          float(normalise_sigma2(o[2]))};
}

GainObsF normalise_gain_obs(const GainObs& o, const ObsScale& s) {
  GainObsF n;
  for (int j = 0; j < 3; ++j) n[j] = float(std::clamp(o[j] / s.dx_mm, -10.0, 10.0));
  n[3] = float(o[3]);
  n[4] = float(normalise_sigma2(o[4]));
  return n;
}

std::vector<int> agent_layer_sizes(int in, const std::vector<int>& hidden, int out, const std::string& who) {
  std::vector<int> sizes{in};
  for (int h : hidden) {
    if (h < 1) throw Error(who + ": hidden layer widths must be >= 1, got " + std::to_string(h));
    sizes.push_back(h);
  }
  sizes.push_back(out);
  return sizes;
}

ReplayBuffer::ReplayBuffer(int64_t capacity) : capacity_(capacity) {
  if (capacity < 1) throw Error("replay buffer: capacity must be >= 1, got " + std::to_string(capacity));
}

void ReplayBuffer::add(const Transition& t) {
  float row[kCols];
  float* p = row;
  for (int j = 0; j < kUpdateObsDim; ++j) *p++ = t.su[j];
  for (int j = 0; j < kGainObsDim; ++j) *p++ = t.sg[j];
  *p++ = float(t.a);
  *p++ = t.k;
  *p++ = t.r_update;
  *p++ = t.r_gain;
  for (int j = 0; j < kUpdateObsDim; ++j) *p++ = t.su_next[j];
  for (int j = 0; j < kGainObsDim; ++j) *p++ = t.sg_next[j];
  *p++ = t.done ? 1.f : 0.f;
  // Grow on demand (a 10^6 buffer is 84 MB; short runs should not pay for it), then overwrite the oldest.
  if (size_ < capacity_) {
    data_.insert(data_.end(), row, row + kCols);
    ++size_;
    next_ = size_ % capacity_;
  } else {
    std::copy(row, row + kCols, data_.begin() + next_ * kCols);
    next_ = (next_ + 1) % capacity_;
  }
  ++added_;
}

void ReplayBuffer::sample(int batch, Rng& rng, Batch& out) const {
  if (size_ == 0) throw Error("replay buffer: sample() from an empty buffer");
  out.su.resize(kUpdateObsDim, batch);
  out.sg.resize(kGainObsDim, batch);
  out.su_next.resize(kUpdateObsDim, batch);
  out.sg_next.resize(kGainObsDim, batch);
  out.a.resize(batch);
  out.k.resize(batch);
  out.r_update.resize(batch);
  out.r_gain.resize(batch);
  out.not_done.resize(batch);
  for (int b = 0; b < batch; ++b) {
    const float* p = data_.data() + int64_t(rng.below(uint64_t(size_))) * kCols;
    for (int j = 0; j < kUpdateObsDim; ++j) out.su(j, b) = *p++;
    for (int j = 0; j < kGainObsDim; ++j) out.sg(j, b) = *p++;
    out.a[b] = int(*p++);
    out.k[b] = *p++;
    out.r_update[b] = *p++;
    out.r_gain[b] = *p++;
    for (int j = 0; j < kUpdateObsDim; ++j) out.su_next(j, b) = *p++;
    for (int j = 0; j < kGainObsDim; ++j) out.sg_next(j, b) = *p++;
    out.not_done[b] = 1.f - *p++;
  }
}

Transition ReplayBuffer::at(int64_t i) const {
  if (i < 0 || i >= size_) throw Error("replay buffer: index " + std::to_string(i) + " out of [0, " + std::to_string(size_) + ")");
  const float* p = data_.data() + i * kCols;
  Transition t;
  for (int j = 0; j < kUpdateObsDim; ++j) t.su[j] = *p++;
  for (int j = 0; j < kGainObsDim; ++j) t.sg[j] = *p++;
  t.a = int(*p++);
  t.k = *p++;
  t.r_update = *p++;
  t.r_gain = *p++;
  for (int j = 0; j < kUpdateObsDim; ++j) t.su_next[j] = *p++;
  for (int j = 0; j < kGainObsDim; ++j) t.sg_next[j] = *p++;
  t.done = *p++ > 0.5f;
  return t;
}

void ReplayBuffer::save_into(nn::TensorFileWriter& out, const std::string& prefix) const {
  const double counters[4] = {double(capacity_), double(size_), double(next_), double(added_)};
  out.add(prefix + "counters", counters, 4, 1);
  if (size_ > 0) out.add(prefix + "data", data_.data(), kCols, int(size_));
}

void ReplayBuffer::load_from(const nn::TensorFileReader& in, const std::string& prefix) {
  double counters[4];
  in.read(prefix + "counters", 4, 1, counters);
  if (int64_t(counters[0]) != capacity_)
    throw Error(in.origin() + ": replay capacity " + std::to_string(int64_t(counters[0])) +
                " in the checkpoint, " + std::to_string(capacity_) + " configured ([agents] replay)");
  size_ = int64_t(counters[1]);
  next_ = int64_t(counters[2]);
  added_ = int64_t(counters[3]);
  data_.assign(size_t(size_ * kCols), 0.f);
  if (size_ > 0) in.read(prefix + "data", kCols, int(size_), data_.data());
}

}  // namespace isc3
