#include "fusion/rigid_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <vector>

#include "core/random.h"

namespace trigait::fusion {
namespace {

// Points on the plane n . p + d = 0 (a random patch around its foot point), a share of them
// moved 0.1-1 m off it, to either side (outliers).
std::vector<Eigen::Vector3d> PlanePoints(core::Rng& rng, const Eigen::Vector3d& normal, double d,
                                         int count, double outlier_share, double noise_m) {
  const Eigen::Vector3d u = normal.unitOrthogonal();
  const Eigen::Vector3d v = normal.cross(u);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < count; ++i) {
    Eigen::Vector3d p = -d * normal + rng.Uniform(-1.5, 1.5) * u + rng.Uniform(-1.5, 1.5) * v +
                        noise_m * rng.Normal01() * normal;
    if (rng.Uniform01() < outlier_share) {
      p += (rng.Uniform01() < 0.5 ? -1.0 : 1.0) * rng.Uniform(0.1, 1.0) * normal;
    }
    points.push_back(p);
  }
  return points;
}

// Exact on noise-free points with 30 % outliers, over random planes: the normal within 1e-9,
// turned toward the expected normal, and the offset with it.
TEST(RigidFitTest, PlaneExactThroughOutliers) {
  core::Rng rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d normal =
        Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(0.5, 1)).normalized();
    const double d = rng.Uniform(0.5, 3.0);
    const auto points = PlanePoints(rng, normal, d, 2000, 0.3, 0.0);
    RansacConfig config;
    config.seed = static_cast<std::uint64_t>(trial);
    // Asked with the opposite sign: the answer is turned toward the expected normal.
    const auto fit = FitPlane(points, -normal + Eigen::Vector3d(0.05, 0, 0), 0.5, config);
    ASSERT_TRUE(fit) << trial;
    EXPECT_LT((fit.value().normal + normal).norm(), 1e-9) << trial;
    EXPECT_NEAR(fit.value().offset_m, -d, 1e-9) << trial;
    EXPECT_GE(fit.value().inliers, 1300) << trial;  // ~1400 on the plane
    EXPECT_LT(fit.value().rms_m, 1e-9) << trial;
  }
}

// The tilt limit chooses between planes: a floor and a larger wall; the floor is found when
// the expected normal is up, the wall when it is horizontal.
TEST(RigidFitTest, PlaneNearestTheExpectedNormal) {
  core::Rng rng(5);
  auto points = PlanePoints(rng, Eigen::Vector3d::UnitZ(), 2.0, 1000, 0.0, 0.002);
  const auto wall = PlanePoints(rng, Eigen::Vector3d::UnitX(), -1.0, 3000, 0.0, 0.002);
  points.insert(points.end(), wall.begin(), wall.end());
  RansacConfig config;
  const auto floor = FitPlane(points, Eigen::Vector3d(0.1, 0.0, 1.0), 0.35, config);
  ASSERT_TRUE(floor);
  EXPECT_GT(floor.value().normal.z(), 0.9999);
  EXPECT_NEAR(floor.value().offset_m, 2.0, 1e-3);
  EXPECT_NEAR(floor.value().rms_m, 0.002, 3e-4);  // the noise, sd 2 mm (bound 15 %)
  const auto found_wall = FitPlane(points, Eigen::Vector3d::UnitX(), 0.35, config);
  ASSERT_TRUE(found_wall);
  EXPECT_GT(found_wall.value().normal.x(), 0.9999);
  // No plane within the limit of a diagonal: none with 3 inliers.
  const auto none = FitPlane(points, Eigen::Vector3d(1, 0, 1), 0.2, config);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error(), FusionError::kTooFewViews);
}

TEST(RigidFitTest, PlaneRefusesTooFewAndNonFinitePoints) {
  RansacConfig config;
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_EQ(FitPlane(two, Eigen::Vector3d::UnitZ(), 0.5, config).error(),
            FusionError::kTooFewViews);
  std::vector<Eigen::Vector3d> bad = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  bad[1].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(FitPlane(bad, Eigen::Vector3d::UnitZ(), 0.5, config).error(),
            FusionError::kNonFiniteInput);
  EXPECT_EQ(FitPlane(std::vector<Eigen::Vector3d>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}},
                     Eigen::Vector3d::Zero(), 0.5, config)
                .error(),
            FusionError::kNonFiniteInput);
}

// Pairs b = R(angle) a + t over a walking-line-like cloud; a share of b replaced by points
// off by 0.3-1 m (outliers).
void MotionPairs(core::Rng& rng, double angle, const Eigen::Vector2d& shift, int count,
                 double outlier_share, double noise_m, std::vector<Eigen::Vector2d>& from,
                 std::vector<Eigen::Vector2d>& to) {
  const Eigen::Rotation2Dd rotation(angle);
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector2d a(rng.Uniform(-2.0, 2.0), rng.Uniform(1.5, 4.0));
    Eigen::Vector2d b = rotation * a + shift;
    b += noise_m * Eigen::Vector2d(rng.Normal01(), rng.Normal01());
    if (rng.Uniform01() < outlier_share) {
      const double off = rng.Uniform(0.3, 1.0);
      const double direction = rng.Uniform(0.0, 2.0 * M_PI);
      b += off * Eigen::Vector2d(std::cos(direction), std::sin(direction));
    }
    from.push_back(a);
    to.push_back(b);
  }
}

// Exact on noise-free pairs with 30 % outliers, random motions.
TEST(RigidFitTest, RigidMotionExactThroughOutliers) {
  core::Rng rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const double angle = rng.Uniform(-M_PI, M_PI);
    const Eigen::Vector2d shift(rng.Uniform(-5, 5), rng.Uniform(-5, 5));
    std::vector<Eigen::Vector2d> from, to;
    MotionPairs(rng, angle, shift, 500, 0.3, 0.0, from, to);
    RansacConfig config;
    config.inlier_distance_m = 0.05;
    config.seed = static_cast<std::uint64_t>(trial);
    const auto fit = FitRigid2D(from, to, {}, config);
    ASSERT_TRUE(fit) << trial;
    EXPECT_NEAR(std::remainder(fit.value().angle_rad - angle, 2 * M_PI), 0.0, 1e-9) << trial;
    EXPECT_LT((fit.value().shift_m - shift).norm(), 1e-9) << trial;
    EXPECT_LT(fit.value().rms_m, 1e-9) << trial;
    EXPECT_GE(fit.value().inliers, 320) << trial;  // ~350 exact pairs
  }
}

// With noise of two sizes in two groups (20 and 80 mm per axis) and 10 % outliers, the
// per-group scales weight the precise pairs: over 40 trials the angle's rms error is well
// below a one-group fit's of the same data (measured: 0.046 against 0.066 deg; bounds: under
// 0.055 deg and under 0.8 x the one-group fit's).
TEST(RigidFitTest, GroupsWeightThePrecisePairs) {
  core::Rng rng(11);
  double grouped_m2 = 0.0;
  double single_m2 = 0.0;
  constexpr int kTrials = 40;
  for (int trial = 0; trial < kTrials; ++trial) {
    const double angle = rng.Uniform(-M_PI, M_PI);
    const Eigen::Vector2d shift(rng.Uniform(-5, 5), rng.Uniform(-5, 5));
    std::vector<Eigen::Vector2d> from, to;
    std::vector<int> groups;
    MotionPairs(rng, angle, shift, 400, 0.1, 0.02, from, to);
    groups.assign(from.size(), 0);
    MotionPairs(rng, angle, shift, 800, 0.1, 0.08, from, to);
    groups.resize(from.size(), 1);
    RansacConfig config;
    config.inlier_distance_m = 0.15;
    const auto grouped = FitRigid2D(from, to, groups, config);
    const auto single = FitRigid2D(from, to, {}, config);
    ASSERT_TRUE(grouped && single);
    grouped_m2 += std::pow(std::remainder(grouped.value().angle_rad - angle, 2 * M_PI), 2);
    single_m2 += std::pow(std::remainder(single.value().angle_rad - angle, 2 * M_PI), 2);
  }
  const double grouped_deg = std::sqrt(grouped_m2 / kTrials) * 180.0 / M_PI;
  const double single_deg = std::sqrt(single_m2 / kTrials) * 180.0 / M_PI;
  EXPECT_LT(grouped_deg, 0.055) << grouped_deg << " " << single_deg;
  EXPECT_LT(grouped_deg, 0.8 * single_deg) << grouped_deg << " " << single_deg;
}

TEST(RigidFitTest, RigidMotionRefusesBadInput) {
  RansacConfig config;
  const std::vector<Eigen::Vector2d> one = {{0, 0}};
  EXPECT_EQ(FitRigid2D(one, one, {}, config).error(), FusionError::kTooFewViews);
  const std::vector<Eigen::Vector2d> two = {{0, 0}, {1, 0}};
  const std::vector<Eigen::Vector2d> three = {{0, 0}, {1, 0}, {2, 0}};
  EXPECT_EQ(FitRigid2D(two, three, {}, config).error(), FusionError::kTooFewViews);
  const std::vector<int> wrong_groups = {0};
  EXPECT_EQ(FitRigid2D(two, two, wrong_groups, config).error(), FusionError::kTooFewViews);
  const std::vector<int> negative = {0, -1};
  EXPECT_EQ(FitRigid2D(two, two, negative, config).error(), FusionError::kInvalidReading);
  std::vector<Eigen::Vector2d> nan = two;
  nan[0].y() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(FitRigid2D(nan, two, {}, config).error(), FusionError::kNonFiniteInput);
}

}  // namespace
}  // namespace trigait::fusion
