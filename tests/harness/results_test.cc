#include "harness/results.h"

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

namespace trigait::harness {
namespace {

TEST(ResultsTest, LookUpMetricWalksDottedPaths) {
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

TEST(ResultsTest, ChecksPassFailAndMissing) {
  nlohmann::json results = {{"rejected_datagrams", 3}};
  Check at_most_zero{"none rejected", "rejected_datagrams", -1e300, 0.0, 4};
  Check at_least_two{"some rejected", "rejected_datagrams", 2.0, 1e300, 5};
  Check missing{"typo", "rejected_datagram", -1e300, 0.0, 6};
  const auto outcomes = EvaluateChecks({at_most_zero, at_least_two, missing}, results);
  ASSERT_EQ(outcomes.size(), 3u);
  EXPECT_FALSE(outcomes[0].pass);
  EXPECT_TRUE(outcomes[1].pass);
  EXPECT_FALSE(outcomes[2].found);
  EXPECT_FALSE(outcomes[2].pass);  // not measured: it cannot be shown to pass
  EXPECT_EQ(results["checks"].size(), 3u);
  EXPECT_EQ(results["checks"][0]["limit"].get<double>(), 0.0);
  EXPECT_TRUE(results["checks"][2]["value"].is_null());
}

TEST(ResultsTest, ReferenceFiguresStandNextToTheMeasuredOnes) {
  nlohmann::json results = {{"accuracy", {{"trilateration", {{"rmse_mm", 14.5}}}}}};
  AddReference({{"accuracy.trilateration.rmse_mm", 12.2}, {"accuracy.single_k9.rmse_mm", 18.0}},
               results);
  ASSERT_EQ(results["reference"].size(), 2u);
  EXPECT_DOUBLE_EQ(results["reference"][0]["measured"].get<double>(), 14.5);
  EXPECT_DOUBLE_EQ(results["reference"][0]["reference"].get<double>(), 12.2);
  EXPECT_TRUE(results["reference"][1]["measured"].is_null());
  const std::string summary =
      SummaryTable({{"fused", nlohmann::json::object()},
                    {"timing",
                     {{"frames", 0},
                      {"within_1ms_pct", 0.0},
                      {"designed_interval_ms", 60.0},
                      {"max_error_ms", 0.0},
                      {"per_sensor", nlohmann::json::object()},
                      {"sync_error_ms", {{"p50", 0.0}, {"p99", 0.0}, {"max", 0.0}}}}},
                    {"reference", results["reference"]}},
                   {});
  EXPECT_NE(summary.find("accuracy.trilateration.rmse_mm"), std::string::npos) << summary;
  EXPECT_NE(summary.find("12.2"), std::string::npos) << summary;
}

TEST(ResultsTest, AccuracyAndTimingFromARunOutput) {
  RunOutput output;
  output.scenario_name = "unit";
  output.simulated_s = 2.0;
  output.wall_s = 0.5;
  output.sensor_names = {"k1"};
  output.designed_interval_ms = 60.0;
  // Two trilaterated hip positions 3 mm and 4 mm off along x: RMSE sqrt((9 + 16) / 2).
  rig::FusedEstimate estimate;
  estimate.joint = core::JointId::kHipLeft;
  estimate.method = "trilateration";
  estimate.p_W_m = {1.003, 2.0, 0.5};
  output.estimates.push_back(estimate);
  output.truths_W_m.push_back({1.0, 2.0, 0.5});
  estimate.p_W_m = {0.996, 2.0, 0.5};
  output.estimates.push_back(estimate);
  output.truths_W_m.push_back({1.0, 2.0, 0.5});
  estimate.p_W_m = {1.0, 2.0, 0.5};
  // A knee seen only by one sensor, and an ankle the trilateration never solved: both are
  // listed with 0 fused positions.
  estimate.joint = core::JointId::kKneeLeft;
  estimate.method = "single_k1";
  output.estimates.push_back(estimate);
  output.truths_W_m.push_back({1.0, 2.0, 0.5});
  output.failure_counts[{"trilateration", core::JointId::kAnkleLeft, "negative_radicand"}] = 5;
  const nlohmann::json results = BuildResults(output);
  EXPECT_DOUBLE_EQ(results["realtime_factor"].get<double>(), 4.0);
  EXPECT_EQ(results["fused"]["hip_left"].get<int>(), 2);
  EXPECT_EQ(results["fused"]["knee_left"].get<int>(), 0);
  EXPECT_EQ(results["fused"]["ankle_left"].get<int>(), 0);
  EXPECT_EQ(
      results["fusion_failures"]["trilateration"]["ankle_left"]["negative_radicand"].get<int>(), 5);
  const auto& hip = results["accuracy"]["trilateration"]["per_joint"]["hip_left"];
  EXPECT_NEAR(hip["rmse_mm"].get<double>(), std::sqrt(12.5), 1e-3);
  EXPECT_NEAR(hip["bias_mm"][0].get<double>(), -0.5, 1e-3);
  EXPECT_NEAR(hip["std_mm"][0].get<double>(), 3.5, 1e-3);
  EXPECT_EQ(results["timing"]["frames"].get<int>(), 0);
  rig::ReceptionRecord first;
  first.sensor = "k1";
  first.sequence = 7;
  first.receive_time_ns = 1'500'000'000;
  rig::ReceptionRecord second = first;
  second.sequence = 8;
  second.has_interval = true;
  second.interval_ms = 60.25;
  second.error_ms = 0.25;
  output.receptions = {first, second};
  EXPECT_EQ(TimingCsv(output),
            "sensor,sequence,interval_ms,error_ms,receive_time_s\n"
            "k1,7,,,1.500000\n"
            "k1,8,60.2500,0.2500,1.500000\n");
  const std::string csv = TrajectoriesCsv(output);
  EXPECT_NE(csv.find("hip_left,trilateration,1003.000,2000.000,500.000,1000.000"),
            std::string::npos)
      << csv;
}

// Every number of a real run's results.json (paper_walk: noise, failures, every tracking state)
// is a metric of the scenario's schema, so a check the loader accepts can find it.
TEST(ResultsTest, SchemaHasEveryMetricOfARealRun) {
  Scenario scenario = LoadScenario(std::string(TRIGAIT_SOURCE_DIR) + "/scenarios/paper_walk.yaml");
  scenario.duration_s = 3.0;
  const RunOutput output = RunSimulation(scenario);
  nlohmann::json results = BuildResults(output);
  AddReference(scenario.reference, results);
  const nlohmann::json schema = ResultsSchema(scenario);
  // Walk the numbers of the results (not the reference list and the per-check entries, which
  // are the scenario's own figures).
  std::vector<std::string> paths;
  std::function<void(const nlohmann::json&, const std::string&)> walk =
      [&](const nlohmann::json& node, const std::string& path) {
        if (node.is_number()) paths.push_back(path);
        if (node.is_array()) {
          for (std::size_t i = 0; i < node.size(); ++i)
            walk(node[i], path + "." + std::to_string(i));
        }
        if (node.is_object()) {
          for (const auto& [key, member] : node.items())
            walk(member, path.empty() ? key : path + "." + key);
        }
      };
  results.erase("reference");
  walk(results, "");
  EXPECT_GT(paths.size(), 250u);
  for (const std::string& path : paths) {
    EXPECT_EQ(UnknownMetricProblem(schema, path), "") << path;
  }
  // A validated rig never has a degenerate triangle: a valid metric this run does not have.
  const std::string never = "fusion_failures.trilateration.hip_left.degenerate_geometry";
  double value = 0.0;
  EXPECT_EQ(UnknownMetricProblem(schema, never), "");
  EXPECT_FALSE(LookUpMetric(results, never, value));
  EXPECT_NE(UnknownMetricProblem(schema, "accuracy.kalman.rmse_mm"), "");
}

}  // namespace
}  // namespace trigait::harness
