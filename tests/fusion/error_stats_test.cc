#include "fusion/error_stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/random.h"

namespace trigait::fusion {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(ErrorStatsTest, EmptyIsAllZeros) {
  const ErrorStats stats;
  EXPECT_EQ(stats.count(), 0);
  EXPECT_EQ(stats.rmse(), 0.0);
  EXPECT_EQ(stats.bias(), Eigen::Vector3d::Zero());
  EXPECT_EQ(stats.stddev(), Eigen::Vector3d::Zero());
  EXPECT_EQ(stats.max_error(), 0.0);
}

TEST(ErrorStatsTest, SmallKnownSample) {
  ErrorStats stats;
  const Eigen::Vector3d truth(1.0, 2.0, 3.0);
  stats.Add(truth + Eigen::Vector3d(1.0, 0.0, -2.0), truth);
  stats.Add(truth + Eigen::Vector3d(3.0, 0.0, 2.0), truth);
  EXPECT_EQ(stats.count(), 2);
  EXPECT_NEAR(stats.bias().x(), 2.0, 1e-15);
  EXPECT_NEAR(stats.bias().y(), 0.0, 1e-15);
  EXPECT_NEAR(stats.bias().z(), 0.0, 1e-15);
  EXPECT_NEAR(stats.stddev().x(), 1.0, 1e-15);
  EXPECT_NEAR(stats.stddev().y(), 0.0, 1e-15);
  EXPECT_NEAR(stats.stddev().z(), 2.0, 1e-15);
  // Norms^2: 5 and 13, RMS sqrt(9) = 3; max sqrt(13).
  EXPECT_NEAR(stats.rmse(), 3.0, 1e-15);
  EXPECT_NEAR(stats.max_error(), std::sqrt(13.0), 1e-15);
}

TEST(ErrorStatsTest, SingleSampleHasZeroSpread) {
  ErrorStats stats;
  stats.Add(Eigen::Vector3d(0.3, -0.4, 0.0), Eigen::Vector3d::Zero());
  EXPECT_EQ(stats.stddev(), Eigen::Vector3d::Zero());
  EXPECT_NEAR(stats.rmse(), 0.5, 1e-15);
}

TEST(ErrorStatsTest, WelfordStaysAccurateWithALargeMeanError) {
  // Errors 1e9 + {-1, 0, +1} m: the population std is sqrt(2/3). The naive
  // sqrt(E[e^2] - E[e]^2) loses it entirely (1e18 squared has ulp 128).
  ErrorStats stats;
  for (const double delta : {-1.0, 0.0, 1.0}) {
    stats.Add(Eigen::Vector3d(1e9 + delta, 0.0, 0.0), Eigen::Vector3d::Zero());
  }
  EXPECT_NEAR(stats.stddev().x(), std::sqrt(2.0 / 3.0), 1e-6);
  EXPECT_NEAR(stats.bias().x(), 1e9, 1e-6);
}

TEST(ErrorStatsTest, MatchesTwoPassOnRandomData) {
  core::Rng rng(77);
  ErrorStats stats;
  std::vector<Eigen::Vector3d> errors;
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector3d truth(rng.Uniform(-5, 5), rng.Uniform(-5, 5), rng.Uniform(-5, 5));
    const Eigen::Vector3d error(rng.Normal(0.01, 0.05), rng.Normal(-0.02, 0.01),
                                rng.Normal(0.0, 0.03));
    errors.push_back(error);
    stats.Add(truth + error, truth);
  }
  // Two-pass reference.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double sum_sq_norm = 0.0;
  for (const auto& e : errors) {
    mean += e;
    sum_sq_norm += e.squaredNorm();
  }
  mean /= static_cast<double>(errors.size());
  Eigen::Vector3d var = Eigen::Vector3d::Zero();
  for (const auto& e : errors) var += (e - mean).cwiseAbs2();
  var /= static_cast<double>(errors.size());
  // Agreement to rounding of the truth (|truth| <= 5 m, so about 1e-15 per sample).
  EXPECT_LT((stats.bias() - mean).norm(), 1e-12);
  EXPECT_LT((stats.stddev() - var.cwiseSqrt()).norm(), 1e-12);
  EXPECT_NEAR(stats.rmse(), std::sqrt(sum_sq_norm / static_cast<double>(errors.size())), 1e-12);
  // And the sampler's parameters within 5 standard errors (sigma / sqrt(5000)).
  EXPECT_NEAR(stats.bias().x(), 0.01, 5 * 0.05 / std::sqrt(5000.0));
  // The std's standard error is sigma / sqrt(2 n) = 1e-4: bound 10 standard errors.
  EXPECT_NEAR(stats.stddev().y(), 0.01, 0.001);
}

TEST(ErrorStatsTest, NonFiniteSamplesAreRejectedNotPoisoning) {
  ErrorStats stats;
  stats.Add(Eigen::Vector3d(1.0, 0.0, 0.0), Eigen::Vector3d::Zero());
  stats.Add(Eigen::Vector3d(kNaN, 0.0, 0.0), Eigen::Vector3d::Zero());
  stats.Add(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, kInf, 0.0));
  stats.Add(Eigen::Vector3d(1e308, 0, 0), Eigen::Vector3d(-1e308, 0, 0));  // Overflows.
  EXPECT_EQ(stats.count(), 1);
  EXPECT_EQ(stats.rejected_count(), 3);
  EXPECT_NEAR(stats.rmse(), 1.0, 1e-15);
  // Only the one finite sample counts: no spread, and the overflowing pair did not become the
  // maximum (it would be infinite).
  EXPECT_EQ(stats.stddev(), Eigen::Vector3d::Zero());
  EXPECT_EQ(stats.bias(), Eigen::Vector3d(1.0, 0.0, 0.0));
  EXPECT_EQ(stats.max_error(), 1.0);
}

TEST(PercentileTest, LinearInterpolation) {
  const std::vector<double> v = {4.0, 1.0, 3.0, 2.0};
  EXPECT_DOUBLE_EQ(Percentile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 100.0), 4.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 50.0), 2.5);
  EXPECT_DOUBLE_EQ(Percentile(v, 25.0), 1.75);
  EXPECT_DOUBLE_EQ(Percentile(v, 95.0), 3.85);
  EXPECT_DOUBLE_EQ(Percentile({7.0}, 30.0), 7.0);
}

TEST(PercentileTest, ExactRanksAndEqualNeighbours) {
  // Unsorted input with negatives: sorted {-3, 0, 10, 20, 30}, positions pct / 100 * 4.
  const std::vector<double> v = {20.0, -3.0, 30.0, 0.0, 10.0};
  EXPECT_EQ(Percentile(v, 25.0), 0.0);          // position 1, an exact rank
  EXPECT_EQ(Percentile(v, 75.0), 20.0);         // position 3
  EXPECT_DOUBLE_EQ(Percentile(v, 12.5), -1.5);  // halfway between -3 and 0
  // Between equal neighbours exactly their value (position 1.5 of {2, 2, 2, 5}); across the
  // step at position 2.49, 2 + 0.49 * 3 = 3.47.
  EXPECT_EQ(Percentile({2.0, 2.0, 2.0, 5.0}, 50.0), 2.0);
  EXPECT_NEAR(Percentile({2.0, 2.0, 2.0, 5.0}, 83.0), 3.47, 1e-12);
}

TEST(PercentileTest, EdgeCases) {
  EXPECT_EQ(Percentile({}, 50.0), 0.0);
  EXPECT_EQ(Percentile({kNaN, kNaN}, 50.0), 0.0);
  // NaN values are dropped; out-of-range and NaN percentiles clamp.
  EXPECT_DOUBLE_EQ(Percentile({1.0, kNaN, 3.0}, 50.0), 2.0);
  EXPECT_DOUBLE_EQ(Percentile({1.0, 3.0}, 150.0), 3.0);
  EXPECT_DOUBLE_EQ(Percentile({1.0, 3.0}, -5.0), 1.0);
  EXPECT_DOUBLE_EQ(Percentile({1.0, 3.0}, kNaN), 1.0);
  // Infinite values give infinities, never NaN.
  EXPECT_EQ(Percentile({1.0, kInf}, 50.0), kInf);
  EXPECT_EQ(Percentile({-kInf, kInf}, 50.0), -kInf);
  EXPECT_EQ(Percentile({-kInf, 1.0}, 50.0), -kInf);
}

}  // namespace
}  // namespace trigait::fusion
