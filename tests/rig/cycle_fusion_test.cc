#include "rig/cycle_fusion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <vector>

#include "tests/rig/rig_fakes.h"

namespace trigait::rig {
namespace {

using testing::ExactMessage;

CycleFusion MakeFusion() {
  return CycleFusion(testing::PaperLikeGeometry(), MultiviewModel{},
                     fusion::TrackingFilterConfig{});
}

// The exact readings of every sensor (no tracker depth) fused directly: per joint, in order,
// the trilateration, the three singles and the least squares, each at the known point; the
// counts say one cycle, 30 estimates, six trilaterations and no failure of the math; without
// the tracker's depths multiview has no views ("too_few_views" per joint).
TEST(CycleFusionTest, FusesACycleJointByJointInAFixedOrder) {
  const RigGeometry geometry = testing::PaperLikeGeometry();
  CycleFusion fusion = MakeFusion();
  std::map<int, MeasurementMessage> inputs;
  for (int sensor = 0; sensor < 3; ++sensor) {
    inputs.emplace(sensor, ExactMessage(geometry, sensor, 7, 1'000'000'000 + sensor * 1000));
  }
  std::vector<FusedEstimate> estimates;
  fusion.Fuse(7, inputs, estimates);
  const std::vector<std::string> order = {"trilateration", "single_k1", "single_k2", "single_k3",
                                          "least_squares"};
  ASSERT_EQ(estimates.size(), 6 * order.size());
  const auto known = testing::KnownJoints();
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    const FusedEstimate& e = estimates[i];
    EXPECT_EQ(e.cycle, 7);
    EXPECT_EQ(e.method, order[i % order.size()]) << i;
    const auto at = std::find_if(known.begin(), known.end(),
                                 [&](const auto& joint) { return joint.first == e.joint; });
    ASSERT_NE(at, known.end());
    EXPECT_LT((e.p_W_m - at->second).Norm(), 1e-9) << e.method;
  }
  // A single at its own capture time; the trilateration at the three's mean.
  EXPECT_EQ(estimates[2].time_ns, 1'000'001'000);
  EXPECT_EQ(estimates[0].time_ns, 1'000'001'000);
  EXPECT_EQ(fusion.counts().cycles_fused, 1u);
  EXPECT_EQ(fusion.counts().estimates, 30u);
  EXPECT_EQ(fusion.counts().trilaterations, 6u);
  EXPECT_EQ(fusion.counts().fusion_failures, 0u);
  EXPECT_EQ(fusion.failure_counts().size(), 6u);
  for (const auto& [joint, p] : known) {
    EXPECT_EQ(fusion.failure_counts().at({"multiview", joint, "too_few_views"}), 1u);
  }
}

// Without k3 there is no trilateration ("incomplete", not a failure of the math) and two ranges
// leave the least squares without a solution ("too_few_views", not a failure either; so for
// multiview, without the tracker's depths); the singles still come. Every reason counted is one
// FusionFailureReasons lists.
TEST(CycleFusionTest, CountsWhyAMethodMadeNothing) {
  const RigGeometry geometry = testing::PaperLikeGeometry();
  CycleFusion fusion = MakeFusion();
  std::map<int, MeasurementMessage> inputs;
  for (int sensor = 0; sensor < 2; ++sensor) {
    inputs.emplace(sensor, ExactMessage(geometry, sensor, 3, 100'000'000));
  }
  std::vector<FusedEstimate> estimates;
  fusion.Fuse(3, inputs, estimates);
  EXPECT_EQ(estimates.size(), 12u);  // two singles per joint
  EXPECT_EQ(fusion.counts().trilaterations, 0u);
  EXPECT_EQ(fusion.counts().fusion_failures, 0u);
  const std::vector<std::string> reasons = FusionFailureReasons();
  for (const auto& [key, count] : fusion.failure_counts()) {
    const auto& [method, joint, reason] = key;
    EXPECT_EQ(count, 1u) << method;
    EXPECT_NE(std::find(reasons.begin(), reasons.end(), reason), reasons.end()) << reason;
  }
  for (const auto& [joint, p] : testing::KnownJoints()) {
    EXPECT_EQ(fusion.failure_counts().at({"trilateration", joint, "incomplete"}), 1u);
    EXPECT_EQ(fusion.failure_counts().at({"least_squares", joint, "too_few_views"}), 1u);
    EXPECT_EQ(fusion.failure_counts().at({"multiview", joint, "too_few_views"}), 1u);
  }
  EXPECT_EQ(fusion.failure_counts().size(), 18u);
}

}  // namespace
}  // namespace trigait::rig
