#include "agents/replay_buffer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"

namespace isc3 {

double normalise_sigma2(double sigma2_mm2) { return (std::log10(std::max(sigma2_mm2, 1e-6)) - 2.68) / 2.0; }
double denormalise_sigma2(double feature) { return std::pow(10.0, 2.0 * feature + 2.68); }

int update_feature_dim(UpdateFeatures f) { return f == UpdateFeatures::Mirror ? kUpdateObsDim + 1 : kUpdateObsDim; }

UpdateFeatures update_features_of(const Config& cfg) {
  return cfg.agents.update_features == "mirror" ? UpdateFeatures::Mirror : UpdateFeatures::Paper;
}

UpdateFeatures update_features_of_dim(int dim, const std::string& who) {
  if (dim == kUpdateObsDim) return UpdateFeatures::Paper;
  if (dim == kUpdateObsDim + 1) return UpdateFeatures::Mirror;
  throw Error(who + ": an update network takes " + std::to_string(kUpdateObsDim) + " (paper) or " +
              std::to_string(kUpdateObsDim + 1) + " (mirror) features, this one " + std::to_string(dim));
}

UpdateObsF normalise_update_obs(const UpdateObs& o, const ObsScale& s) {
  UpdateObsF n(kUpdateObsDim);
  n << float(std::clamp(o[0], -10.0, 10.0)), float(std::min(o[1] / s.tau_slots, 10.0)), float(normalise_sigma2(o[2]));
  return n;
}

UpdateObsF normalise_update_obs(const UpdateObs& o, const TxView& tx, const ObsScale& s, UpdateFeatures f) {
  UpdateObsF n = normalise_update_obs(o, s);
  if (f == UpdateFeatures::Paper) return n;
  if (!tx.has_rx_mirror)
    throw Error("update agent: the mirror feature needs the Tx's copy of the Rx (env.tx_mirror = true)");
  n.conservativeResize(kUpdateObsDim + 1);
  n[kUpdateObsDim] = float(std::min((tx.x_hat_b_mm - tx.rx_skip_mm).norm() / s.dx_mm, 10.0));
  return n;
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

ReplayBuffer::ReplayBuffer(int64_t capacity, int update_dim)
    : capacity_(capacity), update_dim_(update_dim), cols_(2 * (update_dim + kGainObsDim) + 5) {
  if (capacity < 1) throw Error("replay buffer: capacity must be >= 1, got " + std::to_string(capacity));
  if (update_dim < 1 || update_dim > kMaxUpdateFeatures)
    throw Error("replay buffer: update features must be in [1, " + std::to_string(kMaxUpdateFeatures) + "], got " +
                std::to_string(update_dim));
}

void ReplayBuffer::add(const Transition& t) {
  if (t.su.size() != update_dim_ || t.su_next.size() != update_dim_)
    throw Error("replay buffer: a transition with " + std::to_string(t.su.size()) + " update features, the buffer holds " +
                std::to_string(update_dim_));
  constexpr int kMaxCols = 2 * (kMaxUpdateFeatures + kGainObsDim) + 5;
  float row[kMaxCols];
  float* p = row;
  for (int j = 0; j < update_dim_; ++j) *p++ = t.su[j];
  for (int j = 0; j < kGainObsDim; ++j) *p++ = t.sg[j];
  *p++ = float(t.a);
  *p++ = t.k;
  *p++ = t.r_update;
  *p++ = t.r_gain;
  for (int j = 0; j < update_dim_; ++j) *p++ = t.su_next[j];
  for (int j = 0; j < kGainObsDim; ++j) *p++ = t.sg_next[j];
  *p++ = t.done ? 1.f : 0.f;
  // Grow on demand (a 10^6 buffer is 84 MB; short runs should not pay for it), then overwrite the oldest.
  if (size_ < capacity_) {
    data_.insert(data_.end(), row, row + cols_);
    ++size_;
    next_ = size_ % capacity_;
  } else {
    std::copy(row, row + cols_, data_.begin() + next_ * cols_);
    next_ = (next_ + 1) % capacity_;
  }
  ++added_;
}

void ReplayBuffer::sample(int batch, Rng& rng, Batch& out) const {
  if (size_ == 0) throw Error("replay buffer: sample() from an empty buffer");
  out.su.resize(update_dim_, batch);
  out.sg.resize(kGainObsDim, batch);
  out.su_next.resize(update_dim_, batch);
  out.sg_next.resize(kGainObsDim, batch);
  out.a.resize(batch);
  out.k.resize(batch);
  out.r_update.resize(batch);
  out.r_gain.resize(batch);
  out.not_done.resize(batch);
  for (int b = 0; b < batch; ++b) {
    const float* p = data_.data() + int64_t(rng.below(uint64_t(size_))) * cols_;
    for (int j = 0; j < update_dim_; ++j) out.su(j, b) = *p++;
    for (int j = 0; j < kGainObsDim; ++j) out.sg(j, b) = *p++;
    out.a[b] = int(*p++);
    out.k[b] = *p++;
    out.r_update[b] = *p++;
    out.r_gain[b] = *p++;
    for (int j = 0; j < update_dim_; ++j) out.su_next(j, b) = *p++;
    for (int j = 0; j < kGainObsDim; ++j) out.sg_next(j, b) = *p++;
    out.not_done[b] = 1.f - *p++;
  }
}

Transition ReplayBuffer::at(int64_t i) const {
  if (i < 0 || i >= size_) throw Error("replay buffer: index " + std::to_string(i) + " out of [0, " + std::to_string(size_) + ")");
  const float* p = data_.data() + i * cols_;
  Transition t;
  t.su.resize(update_dim_);
  t.su_next.resize(update_dim_);
  for (int j = 0; j < update_dim_; ++j) t.su[j] = *p++;
  for (int j = 0; j < kGainObsDim; ++j) t.sg[j] = *p++;
  t.a = int(*p++);
  t.k = *p++;
  t.r_update = *p++;
  t.r_gain = *p++;
  for (int j = 0; j < update_dim_; ++j) t.su_next[j] = *p++;
  for (int j = 0; j < kGainObsDim; ++j) t.sg_next[j] = *p++;
  t.done = *p++ > 0.5f;
  return t;
}

namespace {

constexpr char kLogMagic[8] = {'I', 'S', 'C', '3', 'R', 'L', 'O', 'G'};
constexpr int64_t kLogHeaderBytes = 16, kSegmentHeaderBytes = 16;
static_assert(std::endian::native == std::endian::little, "the replay log is little-endian, written as the host stores it");

template <typename T>
void put(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}

std::string hex(uint64_t v) {
  char b[24];
  std::snprintf(b, sizeof b, "%016llx", (unsigned long long)v);
  return b;
}

// Cuts `path` to `at` bytes, writes `bytes` there and fsyncs (creates the file when missing).
void write_at(const std::string& path, int64_t at, std::string_view bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(path + ": cannot open the replay log for writing (" + std::strerror(errno) + ")");
  auto fail = [&](const char* what) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw Error(path + ": " + what + " (" + why + ")");
  };
  if (::ftruncate(fd, off_t(at)) != 0) fail("cannot cut the replay log to its last checkpointed length");
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::pwrite(fd, bytes.data() + done, bytes.size() - done, off_t(at + int64_t(done)));
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("append to the replay log failed");
    }
    done += size_t(n);
  }
  if (::fsync(fd) != 0) fail("append to the replay log failed");
  if (::close(fd) != 0) throw Error(path + ": append to the replay log failed (" + std::strerror(errno) + ")");
}

// The first `length` bytes of a log, read in order and hashed as they are read.
class LogPrefix {
 public:
  LogPrefix(const std::string& path, int64_t length) : path_(path), left_(length), in_(path, std::ios::binary) {}
  int64_t offset(int64_t length) const { return length - left_; }
  int64_t left() const { return left_; }
  uint64_t hash() const { return hash_; }
  // Reads n bytes into out; false when fewer than n of the prefix remain.
  bool take(void* out, int64_t n) {
    if (n > left_) return false;
    in_.read(static_cast<char*>(out), std::streamsize(n));
    if (!in_) throw IoError(path_ + ": read failed");
    hash_ = hash_name(std::string_view(static_cast<const char*>(out), size_t(n)), hash_);
    left_ -= n;
    return true;
  }

 private:
  std::string path_;
  int64_t left_;
  std::ifstream in_;
  uint64_t hash_ = kFnv1aBasis;
};

}  // namespace

int64_t ReplayBuffer::save_into(nn::TensorFileWriter& out, const std::string& log_path, const std::string& prefix) {
  std::string bytes;
  if (log_bytes_ == 0) {
    log_hash_ = kFnv1aBasis;
    bytes.append(kLogMagic, sizeof kLogMagic);
    put(bytes, kLogVersion);
    put(bytes, uint32_t(cols_));
  }
  const int64_t first = std::max(logged_, added_ - capacity_);  // the older ones are overwritten
  if (added_ > first) {
    bytes.reserve(bytes.size() + size_t(kSegmentHeaderBytes + (added_ - first) * row_bytes()));
    put(bytes, uint64_t(first));
    put(bytes, uint64_t(added_ - first));
    for (int64_t i = first; i < added_; ++i)
      bytes.append(reinterpret_cast<const char*>(data_.data() + (i % capacity_) * cols_), size_t(row_bytes()));
  }
  write_at(log_path, log_bytes_, bytes);
  log_bytes_ += int64_t(bytes.size());
  log_hash_ = hash_name(bytes, log_hash_);
  logged_ = added_;
  const double mark[5] = {double(capacity_), double(added_), double(log_bytes_), double(log_hash_ >> 32),
                          double(log_hash_ & 0xffffffffu)};
  out.add(prefix + "log", mark, 5, 1);
  return int64_t(bytes.size());
}

void ReplayBuffer::load_from(const nn::TensorFileReader& in, const std::string& log_path, const std::string& prefix) {
  double mark[5];
  in.read(prefix + "log", 5, 1, mark);
  if (mark[0] != double(capacity_))
    throw Error(in.origin() + ": replay capacity " + std::to_string(std::llround(mark[0])) + " in the checkpoint, " +
                std::to_string(capacity_) + " configured ([agents] replay)");
  auto in_range = [](double v, double lo, double hi) { return v >= lo && v <= hi; };
  if (!in_range(mark[1], 0, 9e15) || !in_range(mark[2], double(kLogHeaderBytes), 9e15) ||
      !in_range(mark[3], 0, 4294967295.0) || !in_range(mark[4], 0, 4294967295.0))
    throw Error(in.origin() + ": tensor '" + prefix + "log' is out of range");
  const int64_t added = int64_t(mark[1]), length = int64_t(mark[2]);
  const uint64_t hash = (uint64_t(mark[3]) << 32) | uint64_t(mark[4]);
  const std::string needs = in.origin() + " expects " + std::to_string(length) + " bytes holding " +
                            std::to_string(added) + " transitions";
  std::error_code ec;
  const auto size = std::filesystem::file_size(log_path, ec);
  if (ec) throw Error(log_path + ": cannot read the replay log (" + ec.message() + "); " + needs);
  if (int64_t(size) < length)
    throw Error(log_path + ": replay log of " + std::to_string(size) + " bytes, too short: " + needs +
                " (a torn or replaced log; delete the checkpoint to start over)");

  LogPrefix log(log_path, length);
  auto mismatch = [&](const std::string& what) {
    return Error(log_path + ": does not match " + in.origin() + ": " + what + "; " + needs +
                 " (a log of another run; delete the checkpoint to start over)");
  };
  char header[kLogHeaderBytes];
  log.take(header, kLogHeaderBytes);
  uint32_t version = 0, cols = 0;
  std::memcpy(&version, header + 8, 4);
  std::memcpy(&cols, header + 12, 4);
  if (std::memcmp(header, kLogMagic, sizeof kLogMagic) != 0) throw mismatch("not a replay log (no ISC3RLOG header)");
  if (version != kLogVersion || cols != uint32_t(cols_))
    throw mismatch("log version " + std::to_string(version) + " with " + std::to_string(cols) +
                   " floats per transition, expected version " + std::to_string(kLogVersion) + " with " +
                   std::to_string(cols_));
  // Transition i goes to ring slot i mod capacity; only the last min(added, capacity) are kept.
  const int64_t kept = std::min(added, capacity_), keep_from = added - kept;
  std::vector<float> data(size_t(kept * cols_));
  std::vector<float> scratch(static_cast<size_t>(cols_));
  int64_t end = 0, contiguous_from = 0;  // transitions read so far: [.., end); no gap after contiguous_from
  while (log.left() > 0) {
    const int64_t at = log.offset(length);
    uint64_t seg[2];
    if (!log.take(seg, kSegmentHeaderBytes))
      throw mismatch("a segment header cut at byte " + std::to_string(at));
    const int64_t first = int64_t(seg[0]), n = int64_t(seg[1]);
    if (seg[0] < uint64_t(end) || n < 1 || seg[1] > uint64_t(added) || first > added - n)
      throw mismatch("the segment at byte " + std::to_string(at) + " holds transitions " + std::to_string(first) +
                     " + " + std::to_string(n) + " after " + std::to_string(end));
    if (first > end) contiguous_from = first;
    for (int64_t i = first; i < first + n; ++i) {
      float* row = i >= keep_from ? data.data() + (i % capacity_) * cols_ : scratch.data();
      if (!log.take(row, row_bytes())) throw mismatch("the segment at byte " + std::to_string(at) + " is cut");
    }
    end = first + n;
  }
  if (log.hash() != hash)
    throw mismatch("FNV-1a 64 of its first " + std::to_string(length) + " bytes " + hex(log.hash()) +
                   ", the checkpoint's " + hex(hash));
  if (end != added || contiguous_from > keep_from)
    throw mismatch("it holds transitions up to " + std::to_string(end) + ", contiguous from " +
                   std::to_string(contiguous_from));
  data_ = std::move(data);
  size_ = kept;
  next_ = added % capacity_;
  added_ = logged_ = added;
  log_bytes_ = length;
  log_hash_ = hash;
}

}  // namespace isc3
