#include "fusion/quantile_sketch.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/random.h"
#include "fusion/error_stats.h"

namespace trigait::fusion {
namespace {

// Against the exact percentile of the same values (fusion::Percentile), on log-normal values
// spanning four decades: within the relative accuracy at every percentile, exact at 0 and 100.
TEST(QuantileSketchTest, WithinItsRelativeAccuracyOfTheExactPercentile) {
  core::Rng rng(20261221);
  for (const double accuracy : {1e-2, 1e-3}) {
    QuantileSketch sketch(accuracy, 1e-9);
    std::vector<double> values;
    for (int i = 0; i < 20'000; ++i) {
      const double value = 0.05 * std::exp(2.0 * rng.Normal01());
      values.push_back(value);
      sketch.Add(value);
    }
    EXPECT_EQ(sketch.count(), 20'000);
    for (const double pct : {0.0, 1.0, 10.0, 25.0, 50.0, 75.0, 90.0, 99.0, 99.9, 100.0}) {
      const double exact = Percentile(values, pct);
      EXPECT_LE(std::abs(sketch.Percentile(pct) - exact), accuracy * exact)
          << "pct " << pct << " accuracy " << accuracy;
    }
    EXPECT_EQ(sketch.Percentile(0.0), Percentile(values, 0.0));
    EXPECT_EQ(sketch.Percentile(100.0), Percentile(values, 100.0));
  }
}

// Few values, exactly known: the interpolation between ranks is NumPy's.
TEST(QuantileSketchTest, SmallSamplesInterpolateBetweenRanks) {
  QuantileSketch sketch(1e-4, 1e-9);
  EXPECT_EQ(sketch.Percentile(50.0), 0.0);  // empty
  for (const double value : {4.0, 1.0, 3.0, 2.0}) sketch.Add(value);
  // Ranks 1, 2, 3, 4: p50 at position 1.5 -> 2.5; p25 at 0.75 -> 1.75.
  EXPECT_NEAR(sketch.Percentile(50.0), 2.5, 2.5e-4);
  EXPECT_NEAR(sketch.Percentile(25.0), 1.75, 1.75e-4);
  EXPECT_EQ(sketch.Percentile(0.0), 1.0);
  EXPECT_EQ(sketch.Percentile(100.0), 4.0);
  EXPECT_EQ(sketch.Percentile(150.0), 4.0);         // clamped
  EXPECT_EQ(sketch.Percentile(std::nan("")), 1.0);  // NaN counts as 0
  EXPECT_EQ(sketch.min(), 1.0);
  EXPECT_EQ(sketch.max(), 4.0);
}

// Zeros and values below min_value count as 0; bad values are rejected, not added.
TEST(QuantileSketchTest, ZerosAndRejectedValues) {
  QuantileSketch sketch(1e-3, 1e-6);
  for (const double value : {0.0, 0.0, 5e-7, 1.0}) sketch.Add(value);
  sketch.Add(-1.0);
  sketch.Add(std::nan(""));
  sketch.Add(INFINITY);
  EXPECT_EQ(sketch.count(), 4);
  EXPECT_EQ(sketch.rejected_count(), 3);
  EXPECT_EQ(sketch.Percentile(50.0), 0.0);  // ranks 0 and 5e-7 (< min_value): both 0
  EXPECT_EQ(sketch.max(), 1.0);
  EXPECT_EQ(sketch.bucket_count(), 1u);
}

// The memory is bounded by the range of the values, not by their number: a million values
// over 1e-6 to 1 use at most log_gamma(1e6) + 1 buckets.
TEST(QuantileSketchTest, MemoryBoundedByTheRangeNotTheCount) {
  QuantileSketch sketch(1e-3, 1e-9);
  core::Rng rng(7);
  for (int i = 0; i < 1'000'000; ++i) sketch.Add(std::pow(10.0, rng.Uniform(-6.0, 0.0)));
  const double gamma = (1.0 + 1e-3) / (1.0 - 1e-3);
  EXPECT_LE(static_cast<double>(sketch.bucket_count()), std::log(1e6) / std::log(gamma) + 2.0);
  EXPECT_GT(sketch.bucket_count(), 6000u);  // the range is well covered
  EXPECT_EQ(sketch.count(), 1'000'000);
}

TEST(QuantileSketchTest, RejectsImpossibleParameters) {
  EXPECT_THROW(QuantileSketch(0.0, 1e-9), std::invalid_argument);
  EXPECT_THROW(QuantileSketch(0.5, 1e-9), std::invalid_argument);
  EXPECT_THROW(QuantileSketch(1e-3, 0.0), std::invalid_argument);
  EXPECT_THROW(QuantileSketch(1e-3, INFINITY), std::invalid_argument);
}

}  // namespace
}  // namespace trigait::fusion
