#include "fusion/multiview.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "core/random.h"

namespace trigait::fusion {
namespace {

Eigen::Vector3d RandomPoint(core::Rng& rng, double half_size_m) {
  return {rng.Uniform(-half_size_m, half_size_m), rng.Uniform(-half_size_m, half_size_m),
          rng.Uniform(-half_size_m, half_size_m)};
}

// A view of `truth` from `sensor`, its point displaced by an error drawn from the view's own
// distribution (sigma_across across the ray, sigma_along along it) when `noisy`.
View ViewOf(const Eigen::Vector3d& truth, const Eigen::Vector3d& sensor, double across,
            double along, core::Rng* noise = nullptr) {
  View view{truth, sensor, across, along};
  if (noise != nullptr) {
    const Eigen::Vector3d d = (truth - sensor).normalized();
    Eigen::Vector3d u = d.unitOrthogonal();
    const Eigen::Vector3d w = d.cross(u);
    view.point_W_m += along * noise->Normal01() * d + across * noise->Normal01() * u +
                      across * noise->Normal01() * w;
  }
  return view;
}

// Exact on noise-free data: random rigs of 1-8 sensors around a random point, random sigmas.
TEST(MultiviewTest, ExactOnNoiseFreeViewsOfRandomRigs) {
  core::Rng rng(1);
  for (int trial = 0; trial < 500; ++trial) {
    const int n = 1 + trial % 8;
    const Eigen::Vector3d truth = RandomPoint(rng, 2.0);
    std::vector<View> views;
    for (int i = 0; i < n; ++i) {
      Eigen::Vector3d sensor = RandomPoint(rng, 5.0);
      if ((sensor - truth).norm() < 0.5) sensor += Eigen::Vector3d(1.0, 0.0, 0.0);
      views.push_back(ViewOf(truth, sensor, rng.Uniform(0.001, 0.05), rng.Uniform(0.001, 0.2)));
    }
    MultiviewConfig config;
    config.min_views = 1;
    const auto fix = FuseViews(views, config);
    ASSERT_TRUE(fix.has_value()) << trial;
    EXPECT_LT((fix.value().p_W_m - truth).norm(), 1e-9) << trial;
    EXPECT_LT(fix.value().chi2, 1e-12);
    EXPECT_EQ(fix.value().views_used, n);
    EXPECT_EQ(fix.value().dropped, 0u);
    EXPECT_EQ(fix.value().dof, 3 * (n - 1));
  }
}

// Two orthogonal rays: the information adds per axis, so the covariance is diagonal with
// 1 / (1/along^2 + 1/across^2) on the two ray axes and across^2 / 2 on the third.
TEST(MultiviewTest, CovarianceOfTwoOrthogonalViews) {
  const Eigen::Vector3d truth(0.0, 0.0, 0.0);
  const double across = 0.01, along = 0.03;
  const std::vector<View> views = {ViewOf(truth, {-3.0, 0.0, 0.0}, across, along),
                                   ViewOf(truth, {0.0, -3.0, 0.0}, across, along)};
  const auto fix = FuseViews(views);
  ASSERT_TRUE(fix.has_value());
  const double ray_axis = 1.0 / (1.0 / (along * along) + 1.0 / (across * across));
  const Eigen::Matrix3d& c = fix.value().covariance_m2;
  EXPECT_NEAR(c(0, 0), ray_axis, 1e-15);
  EXPECT_NEAR(c(1, 1), ray_axis, 1e-15);
  EXPECT_NEAR(c(2, 2), across * across / 2.0, 1e-15);
  EXPECT_NEAR(c(0, 1), 0.0, 1e-15);
}

// A view's covariance is its information's inverse.
TEST(MultiviewTest, ViewCovarianceIsTheInformationsInverse) {
  const View view{Eigen::Vector3d(1.0, 2.0, 0.5), Eigen::Vector3d(0.0, 0.0, 2.2), 0.012, 0.04};
  const Eigen::Matrix3d product = ViewCovariance(view) * ViewInformation(view);
  EXPECT_LT((product - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

// With errors as stated, over 20000 fusions of 3 views: the fused error's covariance is the
// reported one (each variance within 5 %; an estimate's sd is sqrt(2/n) = 1 %), chi2's mean is
// its 6 degrees of freedom (within 2 %: its sd is sqrt(12/n) = 0.4 %), and the gate at 3.09
// rejects about 0.1 % of good sets (bound: under 0.4 %, i.e. fewer than 80).
TEST(MultiviewTest, StatisticsMatchTheModel) {
  core::Rng rng(2);
  const Eigen::Vector3d truth(0.5, 2.0, 0.9);
  const std::vector<Eigen::Vector3d> sensors = {{0.0, 0.0, 2.2}, {3.6, 0.0, 2.2}, {1.8, 4.6, 2.2}};
  constexpr int kTrials = 20000;
  Eigen::Matrix3d sum_outer = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d reported = Eigen::Matrix3d::Zero();
  double chi2_sum = 0.0;
  int rejected = 0;
  for (int t = 0; t < kTrials; ++t) {
    std::vector<View> views;
    for (const auto& s : sensors) views.push_back(ViewOf(truth, s, 0.015, 0.04, &rng));
    MultiviewConfig no_gating;
    no_gating.min_views = 3;
    no_gating.gate_z = 1e9;
    const auto fix = FuseViews(views, no_gating);
    ASSERT_TRUE(fix.has_value());
    const Eigen::Vector3d e = fix.value().p_W_m - truth;
    sum_outer += e * e.transpose();
    reported = fix.value().covariance_m2;
    chi2_sum += fix.value().chi2;
    MultiviewConfig gated;
    gated.min_views = 3;
    if (!FuseViews(views, gated).has_value()) ++rejected;
  }
  const Eigen::Matrix3d empirical = sum_outer / kTrials;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(empirical(i, i) / reported(i, i), 1.0, 0.05) << i;
  }
  EXPECT_NEAR(chi2_sum / kTrials / 6.0, 1.0, 0.02);
  EXPECT_LT(rejected, 80);
}

// One bad view (0.5 m off, as an outlier or a swapped leg) among three or four is gated out;
// the rest fuse to within a few of their sigmas of the truth.
TEST(MultiviewTest, OneBadViewIsGatedOut) {
  core::Rng rng(3);
  const Eigen::Vector3d truth(1.0, 2.0, 0.5);
  const std::vector<Eigen::Vector3d> sensors = {
      {0.0, 0.0, 2.2}, {3.6, 0.0, 2.2}, {1.8, 4.6, 2.2}, {-1.0, 3.0, 2.2}};
  for (int n : {3, 4}) {
    for (int bad = 0; bad < n; ++bad) {
      std::vector<View> views;
      for (int i = 0; i < n; ++i) {
        views.push_back(ViewOf(truth, sensors[static_cast<std::size_t>(i)], 0.01, 0.03, &rng));
      }
      views[static_cast<std::size_t>(bad)].point_W_m += Eigen::Vector3d(0.3, -0.3, 0.3);
      const auto fix = FuseViews(views);
      ASSERT_TRUE(fix.has_value()) << n << " " << bad;
      EXPECT_EQ(fix.value().dropped, 1u << bad) << n << " " << bad;
      EXPECT_EQ(fix.value().views_used, n - 1);
      EXPECT_LT((fix.value().p_W_m - truth).norm(), 0.06);
    }
  }
}

// Two views that disagree cannot be told apart: inconsistent. Too few views, bad sigmas,
// non-finite inputs and a point on its own sensor are typed failures.
TEST(MultiviewTest, FailuresAreTyped) {
  const Eigen::Vector3d truth(0.0, 2.0, 1.0);
  std::vector<View> two = {ViewOf(truth, {0.0, 0.0, 1.0}, 0.01, 0.03),
                           ViewOf(truth, {2.0, 2.0, 1.0}, 0.01, 0.03)};
  two[1].point_W_m += Eigen::Vector3d(0.0, 0.0, 0.3);
  EXPECT_EQ(FuseViews(two).error(), FusionError::kInconsistentViews);
  EXPECT_EQ(FuseViews(std::span<const View>(two.data(), 1)).error(), FusionError::kTooFewViews);
  std::vector<View> bad = {ViewOf(truth, {0.0, 0.0, 1.0}, 0.0, 0.03),
                           ViewOf(truth, {2.0, 2.0, 1.0}, 0.01, 0.03)};
  EXPECT_EQ(FuseViews(bad).error(), FusionError::kInvalidReading);
  bad[0].sigma_across_m = 0.01;
  bad[0].point_W_m = bad[0].sensor_W_m;
  EXPECT_EQ(FuseViews(bad).error(), FusionError::kInvalidReading);
  bad[0].point_W_m.x() = std::nan("");
  EXPECT_EQ(FuseViews(bad).error(), FusionError::kNonFiniteInput);
}

// Wilson-Hilferty against the chi-square 0.999 quantiles (z = 3.0902): 16.266 (3 dof), 22.458
// (6), 27.877 (9), 32.909 (12); within 2 % (1.7 % at 3 dof, less above).
TEST(MultiviewTest, TheGateIsTheChiSquareQuantile) {
  EXPECT_NEAR(ChiSquareGate(3, 3.0902) / 16.266, 1.0, 0.02);
  EXPECT_NEAR(ChiSquareGate(6, 3.0902) / 22.458, 1.0, 0.015);
  EXPECT_NEAR(ChiSquareGate(9, 3.0902) / 27.877, 1.0, 0.015);
  EXPECT_NEAR(ChiSquareGate(12, 3.0902) / 32.909, 1.0, 0.015);
  EXPECT_EQ(ChiSquareGate(0, 3.0), 0.0);
}

}  // namespace
}  // namespace trigait::fusion
