#include "core/random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace trigait::core {
namespace {

std::vector<std::uint64_t> Draw(Rng rng, int n) {
  std::vector<std::uint64_t> out;
  for (int i = 0; i < n; ++i) out.push_back(rng.NextU64());
  return out;
}

TEST(RngTest, SameSeedSameSequenceOtherSeedDifferent) {
  EXPECT_EQ(Draw(Rng(42), 100), Draw(Rng(42), 100));
  EXPECT_NE(Draw(Rng(42), 100), Draw(Rng(43), 100));
  Rng a(7), b(7);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.Normal01(), b.Normal01());
}

// An independent transcription of the reference algorithms (Vigna's splitmix64.c and
// xoshiro256starstar.c), to pin Rng to them: a change to the generator would change every
// scenario's numbers.
struct ReferenceXoshiro {
  std::uint64_t s[4];
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t SplitMix(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  std::uint64_t Next() {
    const std::uint64_t result = Rotl(s[1] * 5, 7) * 9;
    const std::uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = Rotl(s[3], 45);
    return result;
  }
};

TEST(RngTest, MatchesReferenceXoshiro256StarStarSeededBySplitMix64) {
  // Known values: SplitMix64's first output for seed 0, and xoshiro256**'s first output for
  // state {1, 2, 3, 4}: rotl(2 * 5, 7) * 9 = 11520.
  std::uint64_t x = 0;
  EXPECT_EQ(ReferenceXoshiro::SplitMix(x), 0xe220a8397b1dcdafULL);
  ReferenceXoshiro small{{1, 2, 3, 4}};
  EXPECT_EQ(small.Next(), 11520u);
  for (const std::uint64_t seed : {0ULL, 1ULL, 0xdeadbeefULL}) {
    std::uint64_t sm = seed;
    ReferenceXoshiro reference{};
    for (auto& word : reference.s) word = ReferenceXoshiro::SplitMix(sm);
    Rng rng(seed);
    for (int i = 0; i < 1000; ++i) ASSERT_EQ(rng.NextU64(), reference.Next()) << seed << " " << i;
  }
}

TEST(RngTest, DeriveIsDeterministicAndNamesAreIndependent) {
  EXPECT_EQ(Draw(Rng::Derive(1, "netsim.link"), 50), Draw(Rng::Derive(1, "netsim.link"), 50));
  EXPECT_NE(Draw(Rng::Derive(1, "netsim.link"), 50), Draw(Rng::Derive(1, "sim.noise"), 50));
  EXPECT_NE(Draw(Rng::Derive(1, "netsim.link"), 50), Draw(Rng::Derive(2, "netsim.link"), 50));
}

TEST(RngTest, UniformRangeAndMean) {
  Rng rng(123);
  const int n = 100000;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.Uniform01();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    const double v = rng.Uniform(-3.0, 5.0);
    ASSERT_GE(v, -3.0);
    ASSERT_LT(v, 5.0);
  }
  // Mean of U(0,1) is 0.5 with standard error sqrt(1/12/n) = 9.1e-4: bound at 5 standard errors.
  EXPECT_NEAR(sum / n, 0.5, 5 * std::sqrt(1.0 / 12.0 / n));
}

TEST(RngTest, NormalMeanAndStddev) {
  Rng rng(2024);
  const int n = 200000;
  double sum = 0.0, sum_sq = 0.0, sum_4 = 0.0;
  int beyond_3_sigma = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.Normal(2.0, 0.5);
    ASSERT_TRUE(std::isfinite(x));
    sum += x;
    const double d = (x - 2.0) / 0.5;
    sum_sq += d * d;
    sum_4 += d * d * d * d;
    if (std::abs(d) > 3.0) ++beyond_3_sigma;
  }
  const double mean = sum / n;
  const double var = sum_sq / n;
  // Bounds at 5 standard errors: mean 0.5/sqrt(n) = 1.1e-3; variance of N(0,1) samples has
  // standard error sqrt(2/n) = 3.2e-3; kurtosis E[d^4] = 3 with standard error sqrt(96/n) = 0.022.
  EXPECT_NEAR(mean, 2.0, 5 * 0.5 / std::sqrt(n));
  EXPECT_NEAR(var, 1.0, 5 * std::sqrt(2.0 / n));
  EXPECT_NEAR(sum_4 / n, 3.0, 5 * std::sqrt(96.0 / n));
  // P(|d| > 3) = 0.0027, expected 540 of n, Poisson sd 23: bound at 5 sd.
  EXPECT_NEAR(beyond_3_sigma, 540, 5 * 23);
}

TEST(RngTest, BernoulliClampsAndMatchesProbability) {
  Rng rng(5);
  int hits = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    ASSERT_FALSE(rng.Bernoulli(0.0));
    ASSERT_FALSE(rng.Bernoulli(-1.0));
    ASSERT_TRUE(rng.Bernoulli(1.0));
    ASSERT_TRUE(rng.Bernoulli(2.0));
    if (rng.Bernoulli(0.3)) ++hits;
  }
  // Binomial sd sqrt(n p (1-p)) = 145: bound at 5 sd.
  EXPECT_NEAR(hits, 30000, 5 * 145);
}

TEST(Fnv1aTest, KnownValues) {
  // FNV-1a 64 test vectors (Fowler, Noll, Vo reference): "" and "a".
  EXPECT_EQ(Fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(Fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(Fnv1a64("foobar"), 0x85944171f73967e8ULL);
  // The hash argument continues a hash: "foo" then "bar" is "foobar".
  EXPECT_EQ(Fnv1a64("bar", Fnv1a64("foo")), 0x85944171f73967e8ULL);
  EXPECT_EQ(Fnv1a64("", 12345), 12345u);
}

TEST(RngTest, NormalIsThePolarMethodOnUniform01) {
  // Pins Normal01 to an independent transcription of Marsaglia's polar method on Uniform01
  // (a change would change every scenario's numbers): one accepted point (u, v) of the unit
  // disc gives u f, then the spare v f, and the pair consumes exactly that point's uniforms.
  Rng rng(31);
  Rng shadow(31);
  const double first = rng.Normal01();
  const double second = rng.Normal01();
  double u = 0.0, v = 0.0, s = 0.0;
  do {
    u = 2.0 * shadow.Uniform01() - 1.0;
    v = 2.0 * shadow.Uniform01() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  EXPECT_DOUBLE_EQ(first, u * std::sqrt(-2.0 * std::log(s) / s));
  EXPECT_DOUBLE_EQ(second, v * std::sqrt(-2.0 * std::log(s) / s));
  EXPECT_EQ(rng.NextU64(), shadow.NextU64());
}

}  // namespace
}  // namespace trigait::core
