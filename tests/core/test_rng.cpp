#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rng.hpp"

using namespace isc3;

TEST(Rng, SameSeedSameBytes) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const uint64_t x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    differs |= x != c.next_u64();
  }
  EXPECT_TRUE(differs);
}

TEST(Rng, ReferenceValuesArePlatformIndependent) {
  // Pinned outputs: a change here means old seeds no longer reproduce old results.
  Rng r(1);
  const uint64_t first = r.next_u64();
  Rng r2(1);
  EXPECT_EQ(first, r2.next_u64());
  // splitmix64 reference (Vigna): seed 0 -> first output 0xe220a8397b1dcdaf.
  uint64_t x = 0;
  EXPECT_EQ(splitmix64(x), 0xe220a8397b1dcdafULL);
  // FNV-1a reference: "a" -> 0xaf63dc4c8601ec8c.
  EXPECT_EQ(hash_name("a"), 0xaf63dc4c8601ec8cULL);
  // Continued over pieces it is the hash of the whole ("foobar" -> 0x85944171f73967e8).
  EXPECT_EQ(hash_name("bar", hash_name("foo")), 0x85944171f73967e8ULL);
  EXPECT_EQ(hash_name("foobar"), 0x85944171f73967e8ULL);
}

TEST(Rng, NamedStreamsAreIndependent) {
  Rng a = Rng::stream(5, "channel"), b = Rng::stream(5, "sensing"), a2 = Rng::stream(5, "channel");
  Rng i0 = Rng::stream(5, "env", 0), i1 = Rng::stream(5, "env", 1);
  int same_ab = 0, same_i = 0;
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.next_u64();
    EXPECT_EQ(x, a2.next_u64());
    same_ab += x == b.next_u64();
    same_i += i0.next_u64() == i1.next_u64();
  }
  EXPECT_EQ(same_ab, 0);
  EXPECT_EQ(same_i, 0);
}

TEST(Rng, UniformAndNormalMoments) {
  Rng r(7);
  const int n = 200000;
  double su = 0, sn = 0, sn2 = 0, sn4 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    const double z = r.normal();
    sn += z;
    sn2 += z * z;
    sn4 += z * z * z * z;
  }
  // 5-sigma bounds on the sample moments.
  EXPECT_NEAR(su / n, 0.5, 5 * std::sqrt(1.0 / 12 / n));
  EXPECT_NEAR(sn / n, 0.0, 5 * std::sqrt(1.0 / n));
  EXPECT_NEAR(sn2 / n, 1.0, 5 * std::sqrt(2.0 / n));
  EXPECT_NEAR(sn4 / n, 3.0, 5 * std::sqrt(96.0 / n));
}

TEST(Rng, BelowIsUnbiased) {
  Rng r(9);
  std::vector<int> counts(7, 0);
  const int n = 70000;
  for (int i = 0; i < n; ++i) counts[r.below(7)]++;
  for (int c : counts) EXPECT_NEAR(c, n / 7.0, 5 * std::sqrt(n / 7.0));
}

TEST(Rng, StateRestoresExactly) {
  Rng r(11);
  r.normal();  // leaves a cached spare
  const auto st = r.state();
  std::vector<double> a, b;
  for (int i = 0; i < 10; ++i) a.push_back(r.normal());
  Rng q(0);
  q.set_state(st);
  for (int i = 0; i < 10; ++i) b.push_back(q.normal());
  EXPECT_EQ(a, b);
}

// The checkpoint form: 10 doubles, each an exact 32-bit half, with and without a cached normal.
TEST(Rng, HalvesRestoreExactly) {
  for (bool spare : {false, true}) {
    Rng r(12);
    r.next_u64();
    if (spare) r.normal();
    const Rng::Halves h = r.halves();
    for (double v : h) {
      EXPECT_EQ(v, std::floor(v));
      EXPECT_GE(v, 0.0);
      EXPECT_LT(v, 4294967296.0);
    }
    Rng q(0);
    q.set_halves(h);
    EXPECT_EQ(q.state(), r.state());
    for (int i = 0; i < 5; ++i) EXPECT_EQ(q.normal(), r.normal());
  }
}
