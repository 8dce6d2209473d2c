#pragma once
// Seeded, reproducible random streams. One generator algorithm (xoshiro256**) with our own
// distributions, so the same seed gives the same bytes with any standard library.
// Each component draws from its own stream: Rng::stream(seed, "channel") is independent of
// Rng::stream(seed, "sensing"), so adding draws in one component never shifts another.
#include <array>
#include <cstdint>
#include <string_view>

namespace isc3 {

class Rng {
 public:
  using State = std::array<uint64_t, 5>;  // 4 words of xoshiro state + cached-normal flag/bits

  explicit Rng(uint64_t seed = 0);
  // An independent stream for a named component, derived from a master seed.
  static Rng stream(uint64_t seed, std::string_view name);
  // A child stream (e.g. per environment index or per episode) derived from this stream's seed key.
  static Rng stream(uint64_t seed, std::string_view name, uint64_t index);

  uint64_t next_u64();
  double uniform();                      // [0, 1), 53 random bits
  double uniform(double lo, double hi);  // [lo, hi)
  double normal();                       // N(0, 1), Marsaglia polar method
  double normal(double mean, double sd) { return mean + sd * normal(); }
  bool bernoulli(double p) { return uniform() < p; }
  uint64_t below(uint64_t n);            // uniform integer in [0, n), unbiased; n > 0

  State state() const;
  void set_state(const State& s);
  // The state as 10 doubles, each an exact 32-bit half of a state word (low half first): how
  // checkpoints, which store doubles, hold a stream (agents/resumable_run.hpp).
  using Halves = std::array<double, 10>;
  Halves halves() const;
  void set_halves(const Halves& h);

  // For std::shuffle and friends.
  using result_type = uint64_t;
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type{0}; }
  result_type operator()() { return next_u64(); }

 private:
  std::array<uint64_t, 4> s_{};
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// 64-bit FNV-1a of a name, used to key streams (and as a checksum of files). Stable across platforms.
// `from` continues the hash of earlier bytes: hash_name(b, hash_name(a)) == hash_name(a + b).
inline constexpr uint64_t kFnv1aBasis = 0xcbf29ce484222325ULL;
uint64_t hash_name(std::string_view name, uint64_t from = kFnv1aBasis);
uint64_t splitmix64(uint64_t& x);

}  // namespace isc3
