#include "core/random.h"

#include <gtest/gtest.h>

#include <array>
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

namespace trigait::core {
namespace {

// A draw is a function of (seed, stream, item, index, lane) alone: the same in any order, and
// different when any of them differs.
TEST(CounterRngTest, DrawsArePureFunctionsOfTheirCounter) {
  const CounterRng stream(7, "frames");
  const CounterRng frame = stream.ForItem(12);
  const auto forward = frame.Bits(5);
  for (std::uint32_t i = 0; i < 100; ++i) frame.Bits(i);  // other draws in between
  EXPECT_EQ(frame.Bits(5), forward);
  EXPECT_EQ(CounterRng(7, "frames").ForItem(12).Bits(5), forward);
  EXPECT_NE(frame.Bits(6), forward);
  EXPECT_NE(frame.Bits(5, 1), forward);
  EXPECT_NE(stream.ForItem(13).Bits(5), forward);
  EXPECT_NE(stream.ForItem(12ULL + (1ULL << 32)).Bits(5), forward);  // the item's high word
  EXPECT_NE(CounterRng(8, "frames").ForItem(12).Bits(5), forward);
  EXPECT_NE(CounterRng(7, "other").ForItem(12).Bits(5), forward);
  EXPECT_EQ(frame.Draw(5).normal, CounterRng(7, "frames").ForItem(12).Draw(5).normal);
  // Draws 2m and 2m + 1 are the pair m, and differ.
  const auto pair = frame.DrawPair(2);
  EXPECT_EQ(frame.Draw(4).normal, pair[0].normal);
  EXPECT_EQ(frame.Draw(5).uniform, pair[1].uniform);
  EXPECT_NE(pair[0].normal, pair[1].normal);
  EXPECT_NE(pair[0].uniform, pair[1].uniform);
}

// Random123's known answers for Philox4x32-10 (its tests/kat_vectors: counter, key ->
// output), through Bits' packing of (index, lane, item) and the key.
TEST(CounterRngTest, PhiloxMatchesRandom123sKnownAnswers) {
  using Words = std::array<std::uint32_t, 4>;
  EXPECT_EQ(CounterRng::FromKey(0, 0).Bits(0, 0),
            (Words{0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8}));
  EXPECT_EQ(CounterRng::FromKey(~0ULL, ~0ULL).Bits(0xffffffff, 0xffffffff),
            (Words{0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd}));
  EXPECT_EQ(CounterRng::FromKey(0x299f31d0a4093822ULL, 0x0370734413198a2eULL)
                .Bits(0x243f6a88, 0x85a308d3),
            (Words{0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1}));
}

// Over 200,000 draws of one item: the normal's mean, variance, kurtosis and 3-sigma tail, and
// the uniform's range and mean, at the bounds of RngTest.NormalMeanAndStddev (5 standard
// errors); the normal and the uniform of one draw are uncorrelated (|r| < 5 / sqrt(n)).
TEST(CounterRngTest, NormalAndUniformStatistics) {
  const CounterRng frame = CounterRng(2024, "stats").ForItem(3);
  const int n = 200000;
  double sum = 0.0, sum_sq = 0.0, sum_4 = 0.0, u_sum = 0.0, cross = 0.0;
  int beyond_3_sigma = 0;
  for (int i = 0; i < n; ++i) {
    const CounterRng::NormalAndUniform draw = frame.Draw(static_cast<std::uint32_t>(i));
    ASSERT_TRUE(std::isfinite(draw.normal));
    ASSERT_GT(draw.uniform, 0.0);
    ASSERT_LT(draw.uniform, 1.0);
    sum += draw.normal;
    sum_sq += draw.normal * draw.normal;
    sum_4 += draw.normal * draw.normal * draw.normal * draw.normal;
    u_sum += draw.uniform;
    cross += draw.normal * (draw.uniform - 0.5);
    if (std::abs(draw.normal) > 3.0) ++beyond_3_sigma;
  }
  EXPECT_NEAR(sum / n, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(sum_sq / n, 1.0, 5 * std::sqrt(2.0 / n));
  EXPECT_NEAR(sum_4 / n, 3.0, 5 * std::sqrt(96.0 / n));
  EXPECT_NEAR(beyond_3_sigma, 540, 5 * 23);
  // Uniform mean 0.5, sd 1 / sqrt(12).
  EXPECT_NEAR(u_sum / n, 0.5, 5 * std::sqrt(1.0 / 12.0 / n));
  EXPECT_NEAR(cross / n / std::sqrt(1.0 / 12.0), 0.0, 5.0 / std::sqrt(n));
}

}  // namespace
}  // namespace trigait::core
