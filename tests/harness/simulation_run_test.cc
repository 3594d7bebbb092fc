#include "harness/simulation_run.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <string>
#include <vector>

namespace trigait::harness {
namespace {

Scenario LoadShipped(const std::string& name) {
  return LoadScenario(std::string(TRIGAIT_SOURCE_DIR) + "/scenarios/" + name);
}

TEST(SimulationRunTest, OptionsOverrideSeedAndDuration) {
  RunOptions options;
  options.seed = 99;
  options.duration_s = 1.5;
  const Scenario scenario = WithOptions(LoadShipped("ideal.yaml"), options);
  EXPECT_EQ(scenario.seed, 99u);
  EXPECT_DOUBLE_EQ(scenario.duration_s, 1.5);
  EXPECT_EQ(WithOptions(LoadShipped("ideal.yaml"), {}).seed, 1u);
}

// The ideal rig in-process: every estimate matches the ground truth taken at its time stamp,
// the timeline is the schedule's, and each cycle renders each sensor's frame once.
TEST(SimulationRunTest, IdealRunMatchesTruthAtEveryEstimate) {
  RunOptions options;
  options.duration_s = 2.0;
  const RunOutput output = RunSimulation(WithOptions(LoadShipped("ideal.yaml"), options));
  ASSERT_EQ(output.estimates.size(), output.truths_W_m.size());
  ASSERT_GT(output.estimates.size(), 500u);
  for (std::size_t i = 0; i < output.estimates.size(); ++i) {
    const core::Vec3 error = output.estimates[i].p_W_m - output.truths_W_m[i];
    ASSERT_LT(error.Norm(), 1e-5) << output.estimates[i].method << " at " << i;
  }
  EXPECT_DOUBLE_EQ(output.designed_interval_ms, 60.0);
  ASSERT_EQ(output.sensor_names.size(), 3u);
  // 2 s of 60 ms cycles (less the start-up sync): one frame per client per cycle at most.
  EXPECT_LE(output.frames_rendered, 3u * 34u);
  EXPECT_GT(output.frames_rendered, 3u * 25u);
  for (const auto& samples : output.sync_error_ms) {
    ASSERT_FALSE(samples.empty());
    for (const double error_ms : samples) EXPECT_LT(std::abs(error_ms), 1e-6);
  }
}

// The ideal rig with every sensor 2.2 m high and looking 20 deg down: the production code
// handles tilted cameras exactly (trilateration and single-sensor positions).
TEST(SimulationRunTest, TiltedIdealRigIsStillExact) {
  RunOptions options;
  options.duration_s = 2.0;
  Scenario scenario = WithOptions(LoadShipped("ideal.yaml"), options);
  for (SensorSetup& sensor : scenario.sensors) {
    sensor.placement.p_WC_m.z = 2.2;
    sensor.placement.pitch_deg = -20.0;
  }
  const RunOutput output = RunSimulation(scenario);
  ASSERT_GT(output.estimates.size(), 500u);
  std::size_t trilaterations = 0;
  for (std::size_t i = 0; i < output.estimates.size(); ++i) {
    const core::Vec3 error = output.estimates[i].p_W_m - output.truths_W_m[i];
    ASSERT_LT(error.Norm(), 1e-5) << output.estimates[i].method << " at " << i;
    if (output.estimates[i].method == "trilateration") ++trilaterations;
  }
  EXPECT_GT(trilaterations, 100u);
}

// A mounting error the server does not know of: k2 is really 5 cm further along x than
// calibrated. The trilateration, exact without it, is now off by centimetres.
TEST(SimulationRunTest, AnUncalibratedMountingErrorShowsInTheEstimates) {
  RunOptions options;
  options.duration_s = 2.0;
  Scenario scenario = WithOptions(LoadShipped("ideal.yaml"), options);
  scenario.sensors[1].mounting_error.position_m = {0.05, 0.0, 0.0};
  const RunOutput output = RunSimulation(scenario);
  double sum_squared_m2 = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < output.estimates.size(); ++i) {
    if (output.estimates[i].method != "trilateration") continue;
    sum_squared_m2 += std::pow((output.estimates[i].p_W_m - output.truths_W_m[i]).Norm(), 2);
    ++n;
  }
  ASSERT_GT(n, 100u);
  const double rmse_m = std::sqrt(sum_squared_m2 / static_cast<double>(n));
  // A 5 cm error of one sphere centre moves the solution by a few cm (bounds: 1-20 cm).
  EXPECT_GT(rmse_m, 0.01);
  EXPECT_LT(rmse_m, 0.20);
}

TEST(SimulationRunTest, SameSeedSameTraceOtherSeedOtherTrace) {
  RunOptions options;
  options.duration_s = 1.0;
  const Scenario walk = LoadShipped("paper_walk.yaml");
  const RunOutput a = RunSimulation(WithOptions(walk, options));
  const RunOutput b = RunSimulation(WithOptions(walk, options));
  options.seed = 2;
  const RunOutput c = RunSimulation(WithOptions(walk, options));
  EXPECT_EQ(a.trace_hash, b.trace_hash);
  EXPECT_EQ(a.events_run, b.events_run);
  ASSERT_EQ(a.estimates.size(), b.estimates.size());
  for (std::size_t i = 0; i < a.estimates.size(); ++i) {
    ASSERT_EQ(a.estimates[i].p_W_m, b.estimates[i].p_W_m) << i;
  }
  EXPECT_NE(a.trace_hash, c.trace_hash);
}

// A stop request ends the run at the next simulated second with what it has; progress is
// reported once per simulated second.
TEST(SimulationRunTest, AStopRequestEndsTheRunWithWhatItHas) {
  RunOptions options;
  options.duration_s = 5.0;
  const Scenario scenario = WithOptions(LoadShipped("ideal.yaml"), options);
  std::atomic<bool> stop{false};
  std::vector<double> progress_s;
  RunControl control;
  control.stop_requested = &stop;
  control.on_progress = [&](double simulated_s, double total_s) {
    progress_s.push_back(simulated_s);
    EXPECT_DOUBLE_EQ(total_s, 5.0);
    if (simulated_s >= 2.0) stop.store(true);
  };
  const RunOutput stopped = RunSimulation(scenario, control);
  EXPECT_TRUE(stopped.interrupted);
  EXPECT_DOUBLE_EQ(stopped.simulated_s, 2.0);
  EXPECT_EQ(progress_s, (std::vector<double>{1.0, 2.0}));
  EXPECT_FALSE(stopped.estimates.empty());
  // The same two seconds as an uninterrupted 2 s run: chunks do not change the events.
  options.duration_s = 2.0;
  const RunOutput whole = RunSimulation(WithOptions(LoadShipped("ideal.yaml"), options));
  EXPECT_FALSE(whole.interrupted);
  EXPECT_EQ(whole.trace_hash, stopped.trace_hash);
  EXPECT_EQ(whole.estimates.size(), stopped.estimates.size());
  // Stopped before it starts: nothing simulated, still a valid output.
  const RunOutput at_once = RunSimulation(scenario, control);
  EXPECT_TRUE(at_once.interrupted);
  EXPECT_DOUBLE_EQ(at_once.simulated_s, 0.0);
  EXPECT_TRUE(at_once.estimates.empty());
}

TEST(SimulationRunTest, AnUnbuildableSceneIsAScenarioError) {
  Scenario scenario = LoadShipped("ideal.yaml");
  scenario.scene.walk.clip_path = "motion/none.bvh";
  try {
    RunSimulation(scenario);
    FAIL() << "expected a ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), "scene");
    EXPECT_NE(std::string(e.what()).find("motion/none.bvh"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace trigait::harness
