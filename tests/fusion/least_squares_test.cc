#include "fusion/least_squares.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <vector>

#include "core/random.h"

namespace trigait::fusion {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

// RangeStart with its basis made once (MakeRangeStartBasis) gives the plain RangeStart's point
// to the bit, for random rigs of 3-7 sensors, on one plane or not, and the same error for
// collinear sensors, too few, a non-finite hint or range.
TEST(LeastSquaresTest, TheStartsBasisMadeOnceGivesTheSameStart) {
  core::Rng rng(6);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 3 + trial % 5;
    std::vector<Eigen::Vector3d> sensors;
    for (int i = 0; i < n; ++i) {
      sensors.emplace_back(rng.Uniform(-4.0, 4.0), rng.Uniform(-4.0, 4.0),
                           trial % 2 == 0 ? 2.2 : rng.Uniform(0.0, 3.0));
    }
    const Eigen::Vector3d truth(rng.Uniform(-1.0, 1.0), rng.Uniform(-1.0, 1.0),
                                rng.Uniform(0.0, 1.0));
    auto observations = ExactRanges(truth, sensors, 0.01);
    for (auto& o : observations) o.range_m += rng.Normal(0.0, 0.02);
    const RangeStartBasis basis = MakeRangeStartBasis(sensors);
    const Eigen::Vector3d hint(0.0, 0.0, -1.0);
    const auto plain = RangeStart(observations, hint);
    const auto with_basis = RangeStart(observations, hint, basis);
    ASSERT_TRUE(plain.has_value() && with_basis.has_value()) << trial;
    EXPECT_EQ(plain.value(), with_basis.value()) << trial;
  }
  const std::vector<Eigen::Vector3d> collinear = {{0, 0, 1}, {1, 0, 1}, {2, 0, 1}, {3, 0, 1}};
  const auto on_a_line = ExactRanges(Eigen::Vector3d(1.0, 1.0, 0.0), collinear, 0.01);
  EXPECT_EQ(RangeStart(on_a_line, Eigen::Vector3d::Zero(), MakeRangeStartBasis(collinear)).error(),
            FusionError::kDegenerateGeometry);
  EXPECT_EQ(RangeStart(on_a_line, Eigen::Vector3d::Zero()).error(),
            FusionError::kDegenerateGeometry);
  const std::vector<Eigen::Vector3d> two = {{0, 0, 1}, {1, 0, 1}};
  EXPECT_EQ(RangeStart(ExactRanges(Eigen::Vector3d::Zero(), two, 0.01), Eigen::Vector3d::Zero(),
                       MakeRangeStartBasis(two))
                .error(),
            FusionError::kTooFewViews);
  const std::vector<Eigen::Vector3d> rig = {{0, 0, 2}, {3, 0, 2}, {1, 4, 2}};
  auto observations = ExactRanges(Eigen::Vector3d(1.0, 1.0, 0.0), rig, 0.01);
  const RangeStartBasis basis = MakeRangeStartBasis(rig);
  EXPECT_EQ(basis.rank, 2);  // three sensors: on one plane
  EXPECT_EQ(RangeStart(observations, Eigen::Vector3d(kNaN, 0, 0), basis).error(),
            FusionError::kNonFiniteInput);
  observations[1].range_m = kNaN;
  EXPECT_EQ(RangeStart(observations, Eigen::Vector3d::Zero(), basis).error(),
            FusionError::kNonFiniteInput);
  EXPECT_EQ(MakeRangeStartBasis(std::vector<Eigen::Vector3d>{{kNaN, 0, 0}, {1, 0, 0}}).rank, 0);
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
  EXPECT_EQ(
      RangeStart(ExactRanges(Eigen::Vector3d(1.0, 2.0, 0.5), line, 0.01), Eigen::Vector3d::Zero())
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
