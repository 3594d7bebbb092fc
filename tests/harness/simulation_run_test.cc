#include "harness/simulation_run.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "harness/results.h"
#include "sim/trc.h"

namespace trigait::harness {
namespace {

Scenario LoadShipped(const std::string& name) {
  return LoadScenario(std::string(TRIGAIT_SOURCE_DIR) + "/scenarios/" + name);
}

// The path of a test's own output folder, and the folder made fresh and empty.
std::string FreshDirPath(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / ("simulation_run_" + name)).string();
}
std::string FreshDir(const std::string& name) {
  std::filesystem::remove_all(FreshDirPath(name));
  std::filesystem::create_directories(FreshDirPath(name));
  return FreshDirPath(name);
}

std::string ReadText(const std::string& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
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
// the timeline is the schedule's, and each cycle renders each sensor's frame once. Measured:
// errors of at most 5e-15 m; bound 1e-9 m (a single float32 on the way would give ~1e-7 m,
// the truth taken 1 ms off ~1 mm).
TEST(SimulationRunTest, IdealRunMatchesTruthAtEveryEstimate) {
  RunOptions options;
  options.duration_s = 2.0;
  const RunOutput output = RunSimulation(WithOptions(LoadShipped("ideal.yaml"), options));
  ASSERT_TRUE(output.has_truth);
  // trilateration, least squares, multiview, filtered, and per sensor its single and its
  // tracker joint. Every method but the tracking filter is exact here; the filter blends each
  // exact fix with its prediction (measured on ideal.yaml, q = 2 m/s^2: RMSE 2.6-9.7 mm per
  // joint; the bound, 50 mm, only guards against a filter that does not follow).
  ASSERT_EQ(output.metrics.accuracy.size(), 10u);
  std::int64_t estimates = 0;
  for (const auto& [method, accuracy] : output.metrics.accuracy) {
    EXPECT_LT(accuracy.all.max_error(), method == "filtered" ? 0.05 : 1e-9) << method;
    EXPECT_EQ(accuracy.all.rejected_count(), 0) << method;
    estimates += accuracy.all.count();
  }
  // 2 s / 60 ms = 33 cycles, less the start-up, of 60 estimates (measured: 32 cycles).
  EXPECT_GE(estimates, 60 * 30);
  EXPECT_EQ(static_cast<std::uint64_t>(estimates), output.server_stats.estimates);
  EXPECT_DOUBLE_EQ(output.designed_interval_ms, 60.0);
  ASSERT_EQ(output.sensor_names.size(), 3u);
  // 2 s of 60 ms cycles (less the start-up sync): one frame per client per cycle at most.
  EXPECT_LE(output.frames_rendered, 3u * 34u);
  EXPECT_GT(output.frames_rendered, 3u * 25u);
  ASSERT_EQ(output.metrics.sync_per_sensor.size(), 3u);
  for (const SyncFigures& sync : output.metrics.sync_per_sensor) {
    EXPECT_GT(sync.abs_error_ms.count(), 25);
    EXPECT_LT(sync.abs_error_ms.max(), 1e-6);
  }
}

// The ideal rig with every sensor 2.2 m high and looking 20 deg down: the production code
// handles tilted cameras exactly (trilateration and single-sensor positions). Measured: errors
// of at most 3e-15 m, 183-192 estimates per method (of 32 cycles x 6 joints; k1 misses a few);
// bounds 1e-9 m and 150.
TEST(SimulationRunTest, TiltedIdealRigIsStillExact) {
  RunOptions options;
  options.duration_s = 2.0;
  Scenario scenario = WithOptions(LoadShipped("ideal.yaml"), options);
  for (SensorSetup& sensor : scenario.sensors) {
    sensor.placement.p_WC_m.z = 2.2;
    sensor.placement.pitch_deg = -20.0;
  }
  const RunOutput output = RunSimulation(scenario);
  ASSERT_EQ(output.metrics.accuracy.size(), 10u);  // every method
  for (const auto& [method, accuracy] : output.metrics.accuracy) {
    EXPECT_LT(accuracy.all.max_error(), method == "filtered" ? 0.05 : 1e-9) << method;
    EXPECT_GE(accuracy.all.count(), 150) << method;
  }
}

// A mounting error the server does not know of: k2 is really 5 cm further along x than
// calibrated. The trilateration, exact without it, is now off by centimetres.
TEST(SimulationRunTest, AnUncalibratedMountingErrorShowsInTheEstimates) {
  RunOptions options;
  options.duration_s = 2.0;
  Scenario scenario = WithOptions(LoadShipped("ideal.yaml"), options);
  scenario.sensors[1].mounting_error.position_m = {0.05, 0.0, 0.0};
  const RunOutput output = RunSimulation(scenario);
  const fusion::ErrorStats& trilateration = output.metrics.accuracy.at("trilateration").all;
  ASSERT_GT(trilateration.count(), 100);
  const double rmse_m = trilateration.rmse();
  // A 5 cm error of one sphere centre moves the solution by about as much. Measured: 5.2 cm;
  // bounds 3-8 cm.
  EXPECT_GT(rmse_m, 0.03);
  EXPECT_LT(rmse_m, 0.08);
}

// The files a run streams: same seed, byte-identical files; another seed, other estimates.
TEST(SimulationRunTest, SameSeedSameTraceAndFilesOtherSeedOther) {
  RunOptions options;
  options.duration_s = 1.0;
  const Scenario walk = LoadShipped("paper_walk.yaml");
  const auto run_into = [&](const std::string& name, const RunOptions& run_options) {
    RunControl control;
    control.out_dir = FreshDir(name);
    return RunSimulation(WithOptions(walk, run_options), control);
  };
  const RunOutput a = run_into("seed1_a", options);
  const RunOutput b = run_into("seed1_b", options);
  options.seed = 2;
  const RunOutput c = run_into("seed2", options);
  EXPECT_EQ(a.trace_hash, b.trace_hash);
  EXPECT_EQ(a.events_run, b.events_run);
  for (const char* file : {"trajectories.csv", "timing.csv", "sync.csv"}) {
    const std::string text_a = ReadText(FreshDirPath("seed1_a") + "/" + file);
    EXPECT_GT(text_a.size(), 100u) << file;
    EXPECT_EQ(text_a, ReadText(FreshDirPath("seed1_b") + "/" + file)) << file;
  }
  EXPECT_NE(ReadText(FreshDirPath("seed1_a") + "/trajectories.csv"),
            ReadText(FreshDirPath("seed2") + "/trajectories.csv"));
  EXPECT_NE(a.trace_hash, c.trace_hash);
  EXPECT_EQ(a.metrics.lost_row_total(), 0);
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
  EXPECT_GT(stopped.server_stats.estimates, 0u);
  // The same two seconds as an uninterrupted 2 s run: chunks do not change the events.
  options.duration_s = 2.0;
  const RunOutput whole = RunSimulation(WithOptions(LoadShipped("ideal.yaml"), options));
  EXPECT_FALSE(whole.interrupted);
  EXPECT_EQ(whole.trace_hash, stopped.trace_hash);
  EXPECT_EQ(whole.server_stats.estimates, stopped.server_stats.estimates);
  // Stopped before it starts: nothing simulated, still a valid output.
  const RunOutput at_once = RunSimulation(scenario, control);
  EXPECT_TRUE(at_once.interrupted);
  EXPECT_DOUBLE_EQ(at_once.simulated_s, 0.0);
  EXPECT_EQ(at_once.server_stats.estimates, 0u);
}

// Every datagram the simulated network was given is accounted for in the output (and so in
// results.json's "network"): with 10 % loss, about a tenth of them are lost (bound: 5
// binomial standard deviations), the rest delivered or still in flight at the end.
TEST(SimulationRunTest, EveryDatagramOfTheNetworkIsAccountedFor) {
  RunOptions options;
  options.duration_s = 5.0;
  Scenario scenario = WithOptions(LoadShipped("ideal.yaml"), options);
  scenario.link.loss_pct = 10.0;
  const RunOutput output = RunSimulation(scenario);
  ASSERT_TRUE(output.has_network);
  const netsim::Network::Stats& n = output.network_stats;
  ASSERT_GT(n.sent, 300u);  // ~80 cycles of 3 measurements, and the sync exchanges
  EXPECT_EQ(n.sent, n.delivered + n.lost + n.overflow + (n.undeliverable - n.unknown_host) +
                        output.network_in_flight);
  const double sent = static_cast<double>(n.sent);
  EXPECT_NEAR(static_cast<double>(n.lost), 0.1 * sent, 5.0 * std::sqrt(sent * 0.1 * 0.9));
  const nlohmann::json results = BuildResults(output);
  EXPECT_EQ(results["network"]["lost"].get<std::uint64_t>(), n.lost);
  EXPECT_EQ(results["network"]["sent"].get<std::uint64_t>(), n.sent);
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

// trajectories.trc (OpenSim's TRC): read back, it holds every cycle's filtered estimate of each
// joint (OpenSim's frame: X = x, Y = z, Z = -y; metres) beside the truth, as trajectories.csv.
TEST(SimulationRunTest, TheTrcFileReadsBackAsTheTrajectories) {
  Scenario scenario = LoadShipped("paper_walk.yaml");
  scenario.duration_s = 4.0;
  RunControl control;
  control.out_dir = FreshDir("trc");
  const RunOutput output = RunSimulation(scenario, control);
  const sim::TrcFile trc = sim::ReadTrc(control.out_dir + "/trajectories.trc");
  EXPECT_EQ(trc.units, "m");
  EXPECT_NEAR(trc.data_rate_hz, 1000.0 / 60.0, 1e-3);
  ASSERT_EQ(trc.marker_names.size(), 12u);
  EXPECT_EQ(trc.marker_names.front(), "filtered_hip_left");
  EXPECT_EQ(trc.marker_names.back(), "truth_ankle_right");
  EXPECT_EQ(static_cast<std::int64_t>(trc.frames.size()), output.metrics.rows.at(RunFile::kTrc));
  ASSERT_GT(trc.frames.size(), 30u);

  // Every filtered row of trajectories.csv is a marker of one frame (frames in time order).
  std::ifstream csv(control.out_dir + "/trajectories.csv");
  std::string line;
  std::getline(csv, line);
  int matched = 0;
  while (std::getline(csv, line)) {
    std::stringstream fields(line);
    std::string time, joint, method, x, y, z, tx, ty, tz;
    for (std::string* field : {&time, &joint, &method, &x, &y, &z, &tx, &ty, &tz}) {
      std::getline(fields, *field, ',');
    }
    if (method != "filtered") continue;
    const int marker = trc.MarkerIndex("filtered_" + joint);
    const int truth = trc.MarkerIndex("truth_" + joint);
    ASSERT_GE(marker, 0) << joint;
    // The frame whose marker is this estimate (1e-5 m: the TRC's 5 decimals).
    bool found = false;
    for (const sim::TrcFrame& frame : trc.frames) {
      const auto& p = frame.markers[static_cast<std::size_t>(marker)];
      if (!p || std::abs(p->x - std::stod(x) / 1000) > 1e-5 ||
          std::abs(p->y - std::stod(z) / 1000) > 1e-5 ||
          std::abs(p->z + std::stod(y) / 1000) > 1e-5) {
        continue;
      }
      const auto& t = frame.markers[static_cast<std::size_t>(truth)];
      ASSERT_TRUE(t.has_value());
      EXPECT_NEAR(t->x, std::stod(tx) / 1000, 1e-5);
      EXPECT_NEAR(t->y, std::stod(tz) / 1000, 1e-5);
      EXPECT_NEAR(t->z, -std::stod(ty) / 1000, 1e-5);
      EXPECT_NEAR(frame.time_s, std::stod(time), 0.02);
      found = true;
      break;
    }
    EXPECT_TRUE(found) << line;
    ++matched;
  }
  EXPECT_GT(matched, 150);
}

}  // namespace
}  // namespace trigait::harness
