#include "harness/results.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "harness/checks.h"
#include "harness/run_recorder.h"

namespace trigait::harness {
namespace {

// Feeds one estimate with its truth to `recorder`.
void AddEstimate(RunRecorder& recorder, core::JointId joint, const std::string& method,
                 const core::Vec3& p_W_m, const core::Vec3& truth_W_m) {
  rig::FusedEstimate estimate;
  estimate.joint = joint;
  estimate.method = method;
  estimate.p_W_m = p_W_m;
  recorder.AddEstimate(estimate, &truth_W_m);
}

TEST(ResultsTest, AccuracyAndFusedCountsFromARunOutput) {
  RunOutput output;
  output.scenario_name = "unit";
  output.simulated_s = 2.0;
  output.wall_s = 0.5;
  output.sensor_names = {"k1"};
  output.designed_interval_ms = 60.0;
  output.has_truth = true;
  RunRecorder recorder(output.sensor_names, {}, "");
  // Two trilaterated hip positions 3 mm and 4 mm off along x: RMSE sqrt((9 + 16) / 2).
  AddEstimate(recorder, core::JointId::kHipLeft, "trilateration", {1.003, 2.0, 0.5},
              {1.0, 2.0, 0.5});
  AddEstimate(recorder, core::JointId::kHipLeft, "trilateration", {0.996, 2.0, 0.5},
              {1.0, 2.0, 0.5});
  // A knee seen only by one sensor, and an ankle the trilateration never solved: both are
  // listed with 0 fused positions.
  AddEstimate(recorder, core::JointId::kKneeLeft, "single_k1", {1.0, 2.0, 0.5}, {1.0, 2.0, 0.5});
  output.failure_counts[{"trilateration", core::JointId::kAnkleLeft, "negative_radicand"}] = 5;
  recorder.Finish();
  output.metrics = recorder.metrics();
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
  EXPECT_EQ(results["accuracy"]["single_k1"]["n"].get<int>(), 1);
  EXPECT_EQ(results["accuracy"]["single_k1"]["rmse_mm"].get<double>(), 0.0);
  EXPECT_EQ(results["files"]["trajectories"]["rows"].get<int>(), 3);
  EXPECT_EQ(results["lost_rows"].get<int>(), 0);
  // Without a truth (a real run) there is no accuracy section.
  output.has_truth = false;
  EXPECT_FALSE(BuildResults(output).contains("accuracy"));
}

// The paper's timing metric on known receptions: |interval - design| per datagram, the share
// within 1 ms (a value of exactly 1 ms is within), the maximum and the mean, overall and per
// sensor; a sensor's first datagram has no interval and is not counted.
TEST(ResultsTest, TimingMetricOnKnownReceptions) {
  RunOutput output;
  output.sensor_names = {"k1", "k2"};
  output.designed_interval_ms = 60.0;
  RunRecorder recorder(output.sensor_names, {}, "");
  const auto reception = [&recorder](const std::string& sensor, bool has_interval,
                                     double error_ms) {
    rig::ReceptionRecord record;
    record.sensor = sensor;
    record.has_interval = has_interval;
    record.interval_ms = 60.0 + error_ms;
    record.error_ms = error_ms;
    recorder.AddReception(record);
  };
  reception("k1", false, 0.0);  // first: not measured
  reception("k1", true, 0.25);
  reception("k1", true, -1.0);  // exactly 1 ms: within
  reception("k1", true, 3.5);
  reception("k2", false, 0.0);
  reception("k2", true, -0.5);
  recorder.Finish();
  output.metrics = recorder.metrics();
  const nlohmann::json timing = BuildResults(output)["timing"];
  EXPECT_EQ(timing["frames"].get<int>(), 4);
  EXPECT_DOUBLE_EQ(timing["within_1ms_pct"].get<double>(), 75.0);
  EXPECT_DOUBLE_EQ(timing["max_error_ms"].get<double>(), 3.5);
  EXPECT_DOUBLE_EQ(timing["mean_abs_error_ms"].get<double>(), 1.3125);  // 5.25 / 4
  EXPECT_DOUBLE_EQ(timing["designed_interval_ms"].get<double>(), 60.0);
  EXPECT_EQ(timing["per_sensor"]["k1"]["frames"].get<int>(), 3);
  EXPECT_DOUBLE_EQ(timing["per_sensor"]["k1"]["within_1ms_pct"].get<double>(), 66.667);
  EXPECT_DOUBLE_EQ(timing["per_sensor"]["k1"]["max_error_ms"].get<double>(), 3.5);
  EXPECT_EQ(timing["per_sensor"]["k2"]["frames"].get<int>(), 1);
  EXPECT_DOUBLE_EQ(timing["per_sensor"]["k2"]["within_1ms_pct"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(timing["per_sensor"]["k2"]["max_error_ms"].get<double>(), 0.5);
}

// Sync percentiles on known samples: |error| of 1..100 us for k1 and 200 us for k2. Exact
// percentiles (NumPy's linear rule) of the 101 values: p50 = 51 us, p99 = 100 us (rank 99 of
// 0..100), max = 200 us; the sketch's are within 0.1 %.
TEST(ResultsTest, SyncPercentilesOnKnownSamples) {
  RunOutput output;
  output.sensor_names = {"k1", "k2"};
  RunRecorder recorder(output.sensor_names, {}, "");
  for (int i = 1; i <= 100; ++i) {
    recorder.AddSyncSample(0, i * 0.06, (i % 2 == 0 ? 1.0 : -1.0) * i * 1e-3);
  }
  recorder.AddSyncSample(1, 1.0, 0.2);
  recorder.Finish();
  output.metrics = recorder.metrics();
  const nlohmann::json sync = BuildResults(output)["timing"]["sync_error_ms"];
  EXPECT_EQ(sync["samples"].get<int>(), 101);
  EXPECT_NEAR(sync["p50"].get<double>(), 0.051, 0.051e-3);
  EXPECT_NEAR(sync["p99"].get<double>(), 0.100, 0.100e-3);
  EXPECT_DOUBLE_EQ(sync["max"].get<double>(), 0.2);
  EXPECT_EQ(sync["per_sensor"]["k1"]["samples"].get<int>(), 100);
  EXPECT_NEAR(sync["per_sensor"]["k1"]["p50"].get<double>(), 0.0505, 0.0505e-3);
  EXPECT_DOUBLE_EQ(sync["per_sensor"]["k1"]["max"].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(sync["per_sensor"]["k2"]["p50"].get<double>(), 0.2);
}

// Every number of a real run's results.json (paper_walk: noise, failures, every tracking state)
// is a metric of the scenario's schema, so a check the loader accepts can find it.
TEST(ResultsTest, SchemaHasEveryMetricOfARealRun) {
  Scenario scenario = LoadScenario(std::string(TRIGAIT_SOURCE_DIR) + "/scenarios/paper_walk.yaml");
  scenario.duration_s = 3.0;
  scenario.tracker_errors.enabled = true;  // so that its figures are in the results too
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
  EXPECT_EQ(UnknownMetricProblem(schema, "sensor_model.tracker_common_offset_mm.knee_left.3"), "");
}

// With the tracker's errors on, results.json gives each tracked joint's common offset (body
// frame, mm, and its length): the subject's, from the scenario's seed; off, no such section.
TEST(ResultsTest, TrackerCommonOffsetsAreReportedWhenTheErrorsAreOn) {
  Scenario scenario = LoadScenario(std::string(TRIGAIT_SOURCE_DIR) + "/scenarios/paper_walk.yaml");
  ASSERT_TRUE(scenario.tracker_errors.enabled);  // the default
  scenario.tracker_errors.enabled = false;
  EXPECT_EQ(BuildResults(StartOutput(scenario)).count("sensor_model"), 0u);
  scenario.tracker_errors.enabled = true;
  const RunOutput output = StartOutput(scenario);
  ASSERT_EQ(output.tracker_common_offset_m.size(), 6u);
  const sim::TrackerErrorModel model(scenario.tracker_errors, scenario.seed, 99);
  EXPECT_EQ(output.tracker_common_offset_m.at(core::JointId::kKneeRight),
            model.CommonOffset(core::JointId::kKneeRight));
  const nlohmann::json offsets =
      BuildResults(output)["sensor_model"]["tracker_common_offset_mm"]["knee_right"];
  ASSERT_EQ(offsets.size(), 4u);
  const core::Vec3 o = model.CommonOffset(core::JointId::kKneeRight);
  EXPECT_NEAR(offsets[0].get<double>(), o.x * 1e3, 0.005);
  EXPECT_NEAR(offsets[2].get<double>(), o.z * 1e3, 0.005);
  EXPECT_NEAR(offsets[3].get<double>(), o.Norm() * 1e3, 0.005);
  EXPECT_GT(offsets[3].get<double>(), 0.0);
  // Another seed, another subject.
  scenario.seed = 2;
  EXPECT_NE(StartOutput(scenario).tracker_common_offset_m.at(core::JointId::kKneeRight), o);
}

}  // namespace
}  // namespace trigait::harness
