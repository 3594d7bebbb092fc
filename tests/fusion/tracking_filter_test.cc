#include "fusion/tracking_filter.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>

#include "core/random.h"

namespace trigait::fusion {
namespace {

constexpr double kDt = 0.06;  // the paper's cycle

// Noise-free fixes of a point moving at constant velocity: after its start the filter follows
// them (a fix with a tiny covariance is taken as it is) and learns the velocity.
TEST(TrackingFilterTest, FollowsExactFixesAndLearnsTheVelocity) {
  TrackingFilter filter;
  const Eigen::Vector3d v(1.2, -0.4, 0.1);
  const Eigen::Matrix3d tiny = 1e-12 * Eigen::Matrix3d::Identity();
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d p = Eigen::Vector3d(0.5, 2.0, 0.9) + v * (k * kDt);
    ASSERT_TRUE(filter.Update(k * kDt, p, tiny));
    EXPECT_LT((filter.position_W_m() - p).norm(), 1e-5) << k;
  }
  EXPECT_LT((filter.velocity_W_m_s() - v).norm(), 1e-3);
}

// Noisy fixes (sd 30 mm per axis) of a point that moves as the filter's model says (a walk at
// 1.2 m/s plus white acceleration of q = 2 m/s^2, drawn exactly from Q per cycle), tracking
// index q dt^2 / sd = 0.24: over 5000 cycles the filtered error's RMS is under 0.9 of the
// fixes' (measured 0.875), its mean square is the filter's own covariance (trace; measured
// 1.003, bound 10 %), and under 0.5 % of fixes are gated out (measured 5; the gate is the
// 0.999 quantile).
TEST(TrackingFilterTest, SmoothsNoisyFixesAsItsCovarianceSays) {
  core::Rng rng(7);
  TrackingFilterConfig config;
  config.acceleration_sd_m_s2 = 2.0;
  TrackingFilter filter(config);
  const double sd = 0.03;
  const Eigen::Matrix3d R = sd * sd * Eigen::Matrix3d::Identity();
  // Q per axis = q^2 [[dt^3/3, dt^2/2], [dt^2/2, dt]] and its Cholesky factor [[a, 0], [b, c]].
  const double q2 = config.acceleration_sd_m_s2 * config.acceleration_sd_m_s2;
  const double a = std::sqrt(q2 * kDt * kDt * kDt / 3.0);
  const double b = q2 * kDt * kDt / 2.0 / a;
  const double c = std::sqrt(q2 * kDt - b * b);
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity(1.2, 0.0, 0.0);
  double raw2 = 0.0, filtered2 = 0.0, reported = 0.0;
  int gated = 0, counted = 0;
  for (int k = 0; k < 5000; ++k) {
    if (k > 0) {
      const Eigen::Vector3d n1(rng.Normal01(), rng.Normal01(), rng.Normal01());
      const Eigen::Vector3d n2(rng.Normal01(), rng.Normal01(), rng.Normal01());
      truth += velocity * kDt + a * n1;
      velocity += b * n1 + c * n2;
    }
    const Eigen::Vector3d fix =
        truth + sd * Eigen::Vector3d(rng.Normal01(), rng.Normal01(), rng.Normal01());
    if (!filter.Update(k * kDt, fix, R)) ++gated;
    if (k < 20) continue;  // the start-up
    raw2 += (fix - truth).squaredNorm();
    filtered2 += (filter.PositionAt(k * kDt) - truth).squaredNorm();
    reported += filter.position_covariance_m2().trace();
    ++counted;
  }
  EXPECT_LT(std::sqrt(filtered2 / raw2), 0.9);
  EXPECT_NEAR(filtered2 / reported, 1.0, 0.1);
  EXPECT_LT(gated, 25) << "gated";
  EXPECT_GT(counted, 4900);
}

// A fix 1 m off is gated out and changes nothing; after max_rejections such fixes in a row the
// filter restarts at the next fix, and so it does after a gap.
TEST(TrackingFilterTest, GatesOutliersAndRestarts) {
  TrackingFilterConfig config;
  config.acceleration_sd_m_s2 = 2.0;
  TrackingFilter filter(config);
  const Eigen::Matrix3d R = 0.02 * 0.02 * Eigen::Matrix3d::Identity();
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(filter.Update(k * kDt, Eigen::Vector3d::Zero(), R));
  const Eigen::Vector3d before = filter.position_W_m();
  EXPECT_FALSE(filter.Update(20 * kDt, Eigen::Vector3d(1.0, 0.0, 0.0), R));
  EXPECT_EQ(filter.position_W_m(), before);
  for (int k = 21; k < 20 + config.max_rejections; ++k) {
    EXPECT_FALSE(filter.Update(k * kDt, Eigen::Vector3d(1.0, 0.0, 0.0), R));
  }
  // max_rejections in a row: the next fix restarts the filter there.
  EXPECT_TRUE(filter.Update(30 * kDt, Eigen::Vector3d(1.0, 0.0, 0.0), R));
  EXPECT_EQ(filter.position_W_m(), Eigen::Vector3d(1.0, 0.0, 0.0));
  // A gap longer than max_gap_s: a restart, even far away.
  EXPECT_TRUE(filter.Update(30 * kDt + config.max_gap_s + 0.1, Eigen::Vector3d(5.0, 0.0, 0.0), R));
  EXPECT_EQ(filter.position_W_m(), Eigen::Vector3d(5.0, 0.0, 0.0));
}

// A fix whose innovation covariance is not positive definite (a negative or NaN variance) is
// refused and counted a rejection; a good one after it is used.
TEST(TrackingFilterTest, RefusesACovarianceThatIsNotPositiveDefinite) {
  TrackingFilter filter;
  const Eigen::Matrix3d R = 0.02 * 0.02 * Eigen::Matrix3d::Identity();
  ASSERT_TRUE(filter.Update(0.0, Eigen::Vector3d::Zero(), R));
  Eigen::Matrix3d negative = R;
  negative(2, 2) = -1.0;
  EXPECT_FALSE(filter.Update(kDt, Eigen::Vector3d::Zero(), negative));
  Eigen::Matrix3d not_a_number = R;
  not_a_number(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(filter.Update(2 * kDt, Eigen::Vector3d::Zero(), not_a_number));
  EXPECT_TRUE(filter.position_W_m().allFinite());
  EXPECT_TRUE(filter.Update(3 * kDt, Eigen::Vector3d::Zero(), R));
}

}  // namespace
}  // namespace trigait::fusion
