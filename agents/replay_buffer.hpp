#pragma once
// The replay buffer shared by both agents of HR-MADRL: it stores the joint transition
// (S, A, R, S', d_o) of paper Algorithm 3, i.e. for slot i
//   S  = {ŝ_i (update obs), s_i (gain obs)}        A = {a_i, k_i}        R = {r_i, −v_i}
//   S' = {ŝ_{i+1}, s_{i+1}}                        d_o = 1 when nothing follows (no bootstrap)
// Observations are stored already normalised (see normalise_* below), rewards already scaled, so a
// sampled batch goes straight into the networks. Sampling is uniform with replacement from a seeded
// Rng that the caller owns, so a run is reproducible and a checkpoint restores it exactly.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/config.hpp"
#include "envs/policies.hpp"
#include "envs/spaces.hpp"

namespace isc3 {
class Rng;
namespace nn {
class TensorFileWriter;
class TensorFileReader;
}  // namespace nn

// Observation normalisation inside the agents (the raw scales differ by four orders of magnitude:
// σ² spans ~5 to ~50 000 mm² over 10-50 dB). Documented in docs/rl.md:
//   m_i        as is, clipped to [-10, 10] (the SFE statistic is already O(1))
//   τ̂_i        τ̂ / T (slots since the last transmission over the warm-up length T), clipped at 10
//   Δx_i       Δx / δ_u (mm over the reward's upper bound, 20 mm), clipped to [-10, 10]
//   a_i        0 or 1
//   σ²         (log10 σ² − 2.68) / 2: ≈ −1 at 50 dB and ≈ +1 at 10 dB
//   ê_skip     (update_features = "mirror") ‖x̂_b,i − what the Rx shows if the Tx skips‖ / δ_u, clipped at 10
struct ObsScale {
  double tau_slots = 80.0;  // T
  double dx_mm = 20.0;      // δ_u
};

// What the update agent's network sees ([agents] update_features, docs/rl.md "What the Tx can know"):
// the paper's [m_i, τ̂_i, σ²], or those and ê_skip from the Tx's mirror of the Rx (TxView::rx_skip_mm).
enum class UpdateFeatures { Paper, Mirror };
inline constexpr int kMaxUpdateFeatures = kUpdateObsDim + 1;
int update_feature_dim(UpdateFeatures f);            // 3 or 4
UpdateFeatures update_features_of(const Config& cfg);  // [agents] update_features
// The features of a network input size (3: paper, 4: mirror); throws isc3::Error naming `who` otherwise.
UpdateFeatures update_features_of_dim(int dim, const std::string& who);

// The normalised observations the networks take (sizes from envs/spaces.hpp). The update agent's has
// a fixed capacity and the size of its features (no allocation).
using UpdateObsF = Eigen::Matrix<float, Eigen::Dynamic, 1, 0, kMaxUpdateFeatures, 1>;
using GainObsF = Eigen::Matrix<float, kGainObsDim, 1>;

// Hidden layer widths of every agent network (docs/spec.md §5: FC 64-128-128-64). The agents take them as an
// option so that the known-optimum tests (tests/rl/test_known_optimum.cpp) can run small networks.
inline const std::vector<int> kAgentHidden{64, 128, 128, 64};
// {in, hidden..., out}; throws isc3::Error naming `who` when a width is below 1.
std::vector<int> agent_layer_sizes(int in, const std::vector<int>& hidden, int out, const std::string& who);
double normalise_sigma2(double sigma2_mm2);
double denormalise_sigma2(double feature);  // the inverse (for σ² ≥ 1e-6 mm²)
// The paper's three features. With Mirror, ê_skip too, from tx (which must carry the mirror: an
// isc3::Error says to set env.tx_mirror otherwise).
UpdateObsF normalise_update_obs(const UpdateObs& o, const ObsScale& s);
UpdateObsF normalise_update_obs(const UpdateObs& o, const TxView& tx, const ObsScale& s, UpdateFeatures f);
GainObsF normalise_gain_obs(const GainObs& o, const ObsScale& s);

struct Transition {
  UpdateObsF su = UpdateObsF::Zero(kUpdateObsDim);          // ŝ_i, normalised
  GainObsF sg = GainObsF::Zero();                           // s_i, normalised
  int a = 0;                                                // a_i applied by the env
  float k = 0;                                              // k_i in [-1, 1] applied
  float r_update = 0, r_gain = 0;                           // scaled r_i and −v_i
  UpdateObsF su_next = UpdateObsF::Zero(kUpdateObsDim);
  GainObsF sg_next = GainObsF::Zero();
  bool done = false;                                        // d_o: terminal, do not bootstrap
};

// A sampled batch, column-major (features x B) as the networks take it.
struct Batch {
  Eigen::MatrixXf su, sg, su_next, sg_next;  // (update features x B), (kGainObsDim x B), ...
  Eigen::VectorXi a;                         // B
  Eigen::RowVectorXf k, r_update, r_gain, not_done;  // 1xB
};

class ReplayBuffer {
 public:
  // update_dim: the update agent's features per observation (update_feature_dim); every added
  // transition must have that many.
  explicit ReplayBuffer(int64_t capacity, int update_dim = kUpdateObsDim);
  void add(const Transition& t);
  int64_t size() const { return size_; }
  int64_t capacity() const { return capacity_; }
  int64_t total_added() const { return added_; }
  int update_dim() const { return update_dim_; }
  int cols() const { return cols_; }  // floats per transition: 2 (update_dim + kGainObsDim) + 5
  int64_t row_bytes() const { return cols_ * int64_t(sizeof(float)); }  // a transition in the log
  // B indices uniform in [0, size) with replacement, drawn from rng.
  void sample(int batch, Rng& rng, Batch& out) const;
  Transition at(int64_t i) const;  // i in [0, size), storage order

  // Checkpoints. The transitions go to an append-only log file, `log_path`; the checkpoint holds the
  // counters and the length and checksum of the log they belong to (docs/rl.md "Checkpoints and
  // resume"). save_into appends the transitions added since the last save (fsynced; any tail past
  // the last saved length is cut first) and returns the bytes it appended. load_from rebuilds the
  // ring from the log's first `length` bytes, refusing, with the file and what was expected, a log
  // that is missing, shorter, or differs in those bytes; a tail past them (a crash between the
  // append and the checkpoint) is ignored and cut by the next save.
  int64_t save_into(nn::TensorFileWriter& out, const std::string& log_path, const std::string& prefix = "replay.");
  void load_from(const nn::TensorFileReader& in, const std::string& log_path, const std::string& prefix = "replay.");

  // The log's layout (all little-endian):
  //   header   8 bytes "ISC3RLOG", u32 version (1), u32 floats per transition (cols())
  //   segments u64 index of its first transition (0-based, over the run), u64 count n, then n
  //            transitions of cols() float32 (su sg a k r_u r_g su' sg' done), oldest first
  // A save appends one segment: the transitions since the last save, or only the last `capacity`
  // of them when more were added (the older ones are overwritten in the ring and never sampled).
  static constexpr uint32_t kLogVersion = 1;

 private:
  int64_t capacity_ = 0, size_ = 0, next_ = 0, added_ = 0;
  int update_dim_ = kUpdateObsDim, cols_ = 0;
  std::vector<float> data_;  // row-major: transition i at data_[i * cols_]
  // The log as of the last save or load: transitions in it, its length and FNV-1a 64 checksum.
  int64_t logged_ = 0, log_bytes_ = 0;
  uint64_t log_hash_ = 0;
};

}  // namespace isc3
