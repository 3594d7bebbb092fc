#include "harness/checks.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace trigait::harness {
namespace {

TEST(ChecksTest, LookUpMetricWalksDottedPaths) {
  const nlohmann::json results = {{"fused", {{"hip_left", 1003}, {"knee_left", 998}}},
                                  {"timing", {{"sync_error_ms", {{"p99", 0.25}}}}},
                                  {"scenario", "x"}};
  double value = 0.0;
  ASSERT_TRUE(LookUpMetric(results, "timing.sync_error_ms.p99", value));
  EXPECT_DOUBLE_EQ(value, 0.25);
  ASSERT_TRUE(LookUpMetric(results, "fused.min", value));
  EXPECT_DOUBLE_EQ(value, 998);
  ASSERT_TRUE(LookUpMetric(results, "fused.max", value));
  EXPECT_DOUBLE_EQ(value, 1003);
  EXPECT_FALSE(LookUpMetric(results, "fused.elbow", value));
  EXPECT_FALSE(LookUpMetric(results, "scenario", value));    // not a number
  EXPECT_FALSE(LookUpMetric(results, "timing.min", value));  // members are not numbers
  const nlohmann::json with_list = {{"std_mm", {1.5, 2.5, 3.5}}};
  ASSERT_TRUE(LookUpMetric(with_list, "std_mm.2", value));
  EXPECT_DOUBLE_EQ(value, 3.5);
  EXPECT_FALSE(LookUpMetric(with_list, "std_mm.3", value));
  EXPECT_FALSE(LookUpMetric(with_list, "std_mm.x", value));
}

TEST(ChecksTest, ChecksPassFailAndMissing) {
  nlohmann::json results = {{"rejected_datagrams", 3}};
  Check at_most_zero{"none rejected", "rejected_datagrams", -1e300, 0.0, 4};
  Check at_least_two{"some rejected", "rejected_datagrams", 2.0, 1e300, 5};
  Check missing{"typo", "rejected_datagram", -1e300, 0.0, 6};
  const auto outcomes = EvaluateChecks({at_most_zero, at_least_two, missing}, results);
  ASSERT_EQ(outcomes.size(), 3u);
  // The first fails on its value (found, 3 > 0), not for want of the metric.
  EXPECT_TRUE(outcomes[0].found);
  EXPECT_EQ(outcomes[0].value, 3.0);
  EXPECT_FALSE(outcomes[0].pass);
  EXPECT_TRUE(outcomes[1].found);
  EXPECT_TRUE(outcomes[1].pass);
  EXPECT_FALSE(outcomes[2].found);
  EXPECT_FALSE(outcomes[2].pass);  // not measured: it cannot be shown to pass
  EXPECT_EQ(results["checks"].size(), 3u);
  EXPECT_EQ(results["checks"][0]["limit"].get<double>(), 0.0);
  EXPECT_TRUE(results["checks"][2]["value"].is_null());
}

TEST(ChecksTest, ReferenceFiguresStandNextToTheMeasuredOnes) {
  nlohmann::json results = {{"accuracy", {{"trilateration", {{"rmse_mm", 14.5}}}}}};
  AddReference({{"accuracy.trilateration.rmse_mm", 12.2}, {"accuracy.single_k9.rmse_mm", 18.0}},
               results);
  ASSERT_EQ(results["reference"].size(), 2u);
  EXPECT_DOUBLE_EQ(results["reference"][0]["measured"].get<double>(), 14.5);
  EXPECT_DOUBLE_EQ(results["reference"][0]["reference"].get<double>(), 12.2);
  EXPECT_TRUE(results["reference"][1]["measured"].is_null());
}

// A value exactly at a bound passes; the smallest step beyond it fails.
TEST(ChecksTest, AValueExactlyAtItsBoundPasses) {
  nlohmann::json results = {{"timing", {{"within_1ms_pct", 95.0}, {"max_error_ms", 2.5}}}};
  const Check at_min{"at min", "timing.within_1ms_pct", 95.0, 1e300, 1};
  const Check at_max{"at max", "timing.max_error_ms", -1e300, 2.5, 2};
  const Check both{"between", "timing.max_error_ms", 2.5, 2.5, 3};
  const Check above_min{"above", "timing.within_1ms_pct", std::nextafter(95.0, 100.0), 1e300, 4};
  const Check below_max{"below", "timing.max_error_ms", -1e300, std::nextafter(2.5, 0.0), 5};
  const auto outcomes = EvaluateChecks({at_min, at_max, both, above_min, below_max}, results);
  ASSERT_EQ(outcomes.size(), 5u);
  EXPECT_TRUE(outcomes[0].pass);
  EXPECT_TRUE(outcomes[1].pass);
  EXPECT_TRUE(outcomes[2].pass);
  EXPECT_FALSE(outcomes[3].pass);
  EXPECT_FALSE(outcomes[4].pass);
  EXPECT_TRUE(results["checks"][0]["pass"].get<bool>());
  EXPECT_FALSE(results["checks"][3]["pass"].get<bool>());
  EXPECT_EQ(results["checks"][3]["name"], "above");
}

// The closest metric is named for a near miss, none for a far one.
TEST(ChecksTest, UnknownMetricNamesTheClosestOne) {
  const nlohmann::json schema = {{"accuracy", {{"trilateration", {{"rmse_mm", 1.0}}}}},
                                 {"fused", {{"hip_left", 1}, {"knee_left", 1}}}};
  EXPECT_EQ(UnknownMetricProblem(schema, "accuracy.trilateration.rmse_mm"), "");
  EXPECT_EQ(UnknownMetricProblem(schema, "fused.min"), "");
  EXPECT_EQ(UnknownMetricProblem(schema, "accuracy.trilateraton.rmse_mm"),
            "unknown metric 'accuracy.trilateraton.rmse_mm': no run of this scenario has it "
            "(did you mean 'accuracy.trilateration.rmse_mm'?)");
  EXPECT_EQ(UnknownMetricProblem(schema, "gait.cadence_steps_per_min"),
            "unknown metric 'gait.cadence_steps_per_min': no run of this scenario has it");
}

}  // namespace
}  // namespace trigait::harness
