#include "fusion/least_squares.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "core/random.h"

namespace trigait::fusion {
namespace {

std::vector<RangeObservation> ExactRanges(const Eigen::Vector3d& truth,
                                          const std::vector<Eigen::Vector3d>& sensors,
                                          double sigma_m) {
  std::vector<RangeObservation> observations;
  for (const auto& s : sensors) observations.push_back({s, (truth - s).norm(), sigma_m});
  return observations;
}

// Exact on noise-free ranges of random rigs: 3-7 sensors anywhere or on one plane, started from
// RangeStart with a hint on the point's side (three sensors are always on one plane: points
// within 0.2 m of it, where the height is ill-determined, are left out).
TEST(LeastSquaresTest, ExactOnNoiseFreeRangesOfRandomRigs) {
  core::Rng rng(4);
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 3 + trial % 5;
    const bool planar = trial % 2 == 0;
    std::vector<Eigen::Vector3d> sensors;
    for (int i = 0; i < n; ++i) {
      sensors.emplace_back(rng.Uniform(-4.0, 4.0), rng.Uniform(-4.0, 4.0),
                           planar ? 2.2 : rng.Uniform(0.0, 3.0));
    }
    const Eigen::Vector3d truth(rng.Uniform(-1.0, 1.0), rng.Uniform(-1.0, 1.0),
                                rng.Uniform(0.0, 1.0));
    if (n == 3) {
      const Eigen::Vector3d normal = (sensors[1] - sensors[0]).cross(sensors[2] - sensors[0]);
      if (std::abs(normal.normalized().dot(truth - sensors[0])) < 0.2) continue;
    }
    const auto observations = ExactRanges(truth, sensors, 0.01);
    const auto start = RangeStart(observations, truth);
    ASSERT_TRUE(start.has_value()) << trial;
    const auto fix = LeastSquaresRanges(observations, start.value());
    ASSERT_TRUE(fix.has_value()) << trial << " " << FusionErrorName(fix.error());
    EXPECT_LT((fix.value().p_W_m - truth).norm(), 1e-8) << trial;
    EXPECT_LT(fix.value().rms_residual_m, 1e-9);
  }
}

// Three sensors on one plane: the two mirror solutions, chosen by the hint's side.
TEST(LeastSquaresTest, CoplanarSensorsGiveTheHintsSide) {
  const std::vector<Eigen::Vector3d> sensors = {{0.0, 0.0, 2.2}, {3.6, 0.0, 2.2}, {1.8, 4.6, 2.2}};
  const Eigen::Vector3d below(1.0, 2.0, 0.5);
  const Eigen::Vector3d above(1.0, 2.0, 3.9);  // the mirror image in z = 2.2
  const auto observations = ExactRanges(below, sensors, 0.01);
  const auto down = RangeStart(observations, Eigen::Vector3d(0.0, 0.0, 0.0));
  const auto up = RangeStart(observations, Eigen::Vector3d(0.0, 0.0, 5.0));
  ASSERT_TRUE(down.has_value() && up.has_value());
  EXPECT_LT((LeastSquaresRanges(observations, down.value()).value().p_W_m - below).norm(), 1e-9);
  EXPECT_LT((LeastSquaresRanges(observations, up.value()).value().p_W_m - above).norm(), 1e-9);
}

// With range noise as stated, the fix's covariance is the reported (J^T J)^-1: over 20000
// fixes of 4 sensors (two heights), each variance within 5 % (an estimate's sd: 1 %).
TEST(LeastSquaresTest, CovarianceMatchesTheScatter) {
  core::Rng rng(5);
  const std::vector<Eigen::Vector3d> sensors = {
      {0.0, 0.0, 2.2}, {3.6, 0.0, 2.2}, {1.8, 4.6, 2.2}, {1.8, -1.0, 0.3}};
  const Eigen::Vector3d truth(1.2, 2.0, 0.9);
  constexpr int kTrials = 20000;
  constexpr double kSigma = 0.01;
  Eigen::Matrix3d sum_outer = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d reported = Eigen::Matrix3d::Zero();
  for (int t = 0; t < kTrials; ++t) {
    auto observations = ExactRanges(truth, sensors, kSigma);
    for (auto& o : observations) o.range_m += kSigma * rng.Normal01();
    const auto fix = LeastSquaresRanges(observations, truth);
    ASSERT_TRUE(fix.has_value());
    const Eigen::Vector3d e = fix.value().p_W_m - truth;
    sum_outer += e * e.transpose();
    reported = fix.value().covariance_m2;
  }
  const Eigen::Matrix3d empirical = sum_outer / kTrials;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(empirical(i, i) / reported(i, i), 1.0, 0.05) << i;
}

// A point on the plane of coplanar sensors has no determined height; collinear sensors no
// start; too few, bad and non-finite inputs are typed failures.
TEST(LeastSquaresTest, FailuresAreTyped) {
  const std::vector<Eigen::Vector3d> plane = {{0.0, 0.0, 2.2}, {3.6, 0.0, 2.2}, {1.8, 4.6, 2.2}};
  const auto on_plane = ExactRanges(Eigen::Vector3d(1.0, 2.0, 2.2), plane, 0.01);
  EXPECT_EQ(LeastSquaresRanges(on_plane, Eigen::Vector3d(1.0, 2.0, 2.2)).error(),
            FusionError::kDegenerateGeometry);
  const std::vector<Eigen::Vector3d> line = {{0.0, 0.0, 2.2}, {1.0, 0.0, 2.2}, {2.0, 0.0, 2.2}};
  EXPECT_EQ(RangeStart(ExactRanges(Eigen::Vector3d(1.0, 2.0, 0.5), line, 0.01),
                       Eigen::Vector3d::Zero())
                .error(),
            FusionError::kDegenerateGeometry);
  auto observations = ExactRanges(Eigen::Vector3d(1.0, 2.0, 0.5), plane, 0.01);
  EXPECT_EQ(LeastSquaresRanges(std::span<const RangeObservation>(observations.data(), 2),
                               Eigen::Vector3d::Zero())
                .error(),
            FusionError::kTooFewViews);
  observations[1].sigma_m = 0.0;
  EXPECT_EQ(LeastSquaresRanges(observations, Eigen::Vector3d::Zero()).error(),
            FusionError::kInvalidReading);
  observations[1].sigma_m = 0.01;
  observations[2].range_m = std::nan("");
  EXPECT_EQ(LeastSquaresRanges(observations, Eigen::Vector3d::Zero()).error(),
            FusionError::kNonFiniteInput);
}

}  // namespace
}  // namespace trigait::fusion
