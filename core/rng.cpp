#include "core/rng.hpp"

#include <bit>
#include <cmath>
#include <cstring>

namespace isc3 {

uint64_t splitmix64(uint64_t& x) {
  uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

uint64_t hash_name(std::string_view name, uint64_t from) {
  uint64_t h = from;
  for (unsigned char c : name) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

Rng::Rng(uint64_t seed) {
  uint64_t x = seed;
  for (auto& w : s_) w = splitmix64(x);
}

Rng Rng::stream(uint64_t seed, std::string_view name) {
  uint64_t x = seed ^ hash_name(name);
  return Rng(splitmix64(x));
}

Rng Rng::stream(uint64_t seed, std::string_view name, uint64_t index) {
  uint64_t x = seed ^ hash_name(name);
  uint64_t key = splitmix64(x);
  uint64_t y = key ^ (index * 0xd1b54a32d192ed03ULL + 0x632be59bd9b4e019ULL);
  return Rng(splitmix64(y));
}

uint64_t Rng::next_u64() {
  const uint64_t result = std::rotl(s_[1] * 5, 7) * 9;
  const uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = std::rotl(s_[3], 45);
  return result;
}

double Rng::uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

double Rng::uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u, v, s;
  do {
    u = 2.0 * uniform() - 1.0;
    v = 2.0 * uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double f = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * f;
  has_spare_ = true;
  return u * f;
}

uint64_t Rng::below(uint64_t n) {
  // Lemire's nearly-divisionless method with rejection: unbiased.
  __uint128_t m = static_cast<__uint128_t>(next_u64()) * n;
  uint64_t l = static_cast<uint64_t>(m);
  if (l < n) {
    const uint64_t t = (0 - n) % n;
    while (l < t) {
      m = static_cast<__uint128_t>(next_u64()) * n;
      l = static_cast<uint64_t>(m);
    }
  }
  return static_cast<uint64_t>(m >> 64);
}

Rng::State Rng::state() const {
  uint64_t spare_bits = 0;
  std::memcpy(&spare_bits, &spare_, sizeof spare_bits);
  // The cached normal is kept only if present; the flag rides in the low bit of a separate word
  // would lose bits, so we store the spare itself and mark absence with an all-ones pattern.
  return {s_[0], s_[1], s_[2], s_[3], has_spare_ ? spare_bits : ~uint64_t{0}};
}

void Rng::set_state(const State& st) {
  for (int i = 0; i < 4; ++i) s_[i] = st[i];
  has_spare_ = st[4] != ~uint64_t{0};
  if (has_spare_) std::memcpy(&spare_, &st[4], sizeof spare_);
}

Rng::Halves Rng::halves() const {
  const State s = state();
  Halves h{};
  for (size_t k = 0; k < s.size(); ++k) {
    h[2 * k] = double(uint32_t(s[k] & 0xffffffffu));
    h[2 * k + 1] = double(uint32_t(s[k] >> 32));
  }
  return h;
}

void Rng::set_halves(const Halves& h) {
  State s{};
  for (size_t k = 0; k < s.size(); ++k) s[k] = uint64_t(h[2 * k]) | (uint64_t(h[2 * k + 1]) << 32);
  set_state(s);
}

}  // namespace isc3
