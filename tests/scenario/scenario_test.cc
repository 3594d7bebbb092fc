// End-to-end: the trigait binary on the scenario files, as a user or CI runs it.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "scenario_test_util.h"

namespace {

using trigait_test::CommandResult;
using trigait_test::OutDir;
using trigait_test::ReadJson;
using trigait_test::RunTrigait;
using trigait_test::Scenario;

// The results without the fields that depend on the machine's speed.
nlohmann::json WithoutWallClock(nlohmann::json results) {
  results.erase("wall_s");
  results.erase("realtime_factor");
  return results;
}

// Every line of a file.
std::int64_t LineCount(const std::string& path) {
  std::ifstream file(path);
  std::int64_t lines = 0;
  std::string line;
  while (std::getline(file, line)) ++lines;
  return lines;
}

// Every file's bytes.
std::string FileText(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

// Every shipped scenario: the names of scenarios/*.yaml (so a new one cannot be left out).
std::vector<std::string> ShippedScenarioNames() { return trigait_test::ScenarioNamesIn(""); }

// The shipped scenarios are regression tests: each runs for its full duration and must pass
// every check in its file. A failure names each failing check with its value and bounds.
class ShippedScenarioTest : public testing::TestWithParam<std::string> {};

TEST_P(ShippedScenarioTest, PassesEveryCheckInItsFile) {
  const std::string name = GetParam();
  const std::string out = OutDir("shipped_" + name);
  // Against its accepted baseline (scripts/accept-baselines), with the JUnit report CI reads.
  const std::string baseline = Scenario("baselines/" + name + ".json");
  const CommandResult run =
      RunTrigait("run " + Scenario(name + ".yaml") + " --out " + out + " --baseline " + baseline +
                 " --junit " + out + "/junit.xml");
  const nlohmann::json results = ReadJson(out + "/results.json");
  ASSERT_TRUE(results.contains("checks")) << run.output;
  // No metric regressed against the baseline (a regression names itself in the output; if it
  // is meant, accept new baselines: scripts/accept-baselines NAME).
  const nlohmann::json comparison = ReadJson(out + "/comparison.json");
  EXPECT_FALSE(comparison.value("regressed", true)) << run.output;
  EXPECT_GT(comparison["metrics"].size(), 100u);
  const std::string junit_text = FileText(out + "/junit.xml");
  const std::size_t cases = results["checks"].size() + comparison["metrics"].size();
  EXPECT_NE(junit_text.find("tests=\"" + std::to_string(cases) + "\" failures=\"0\""),
            std::string::npos)
      << junit_text.substr(0, 400);
  // Every check of the file was evaluated (`trigait check` counts them) and passed.
  const CommandResult check = RunTrigait("check " + Scenario(name + ".yaml"));
  EXPECT_NE(check.output.find(std::to_string(results["checks"].size()) + " checks)"),
            std::string::npos)
      << check.output;
  EXPECT_GE(results["checks"].size(), 3u);
  for (const nlohmann::json& outcome : results["checks"]) {
    if (outcome["pass"].get<bool>()) continue;
    ADD_FAILURE() << name << ": check '" << outcome["name"].get<std::string>()
                  << "' failed: " << outcome["metric"].get<std::string>() << " = "
                  << outcome["value"].dump() << ", min " << outcome.value("min", -1e300) << ", max "
                  << outcome.value("max", 1e300);
  }
  EXPECT_EQ(run.exit_status, 0) << run.output;
  // The whole run, nothing lost: every row the results count is in its file.
  EXPECT_FALSE(results["interrupted"].get<bool>());
  EXPECT_EQ(results["lost_rows"].get<int>(), 0);
  for (const char* file : {"trajectories", "timing", "sync"}) {
    EXPECT_EQ(LineCount(out + "/" + file + ".csv"),
              results["files"][file]["rows"].get<std::int64_t>() + 1)
        << file;
  }
  EXPECT_EQ(results["files"]["trajectories"]["rows"].get<std::int64_t>(),
            results["server"]["estimates"].get<std::int64_t>());
  // trajectories.trc: its 6 header lines (OpenSim's, with the blank one) and a row per frame.
  EXPECT_EQ(LineCount(out + "/trajectories.trc"),
            results["files"]["trc"]["rows"].get<std::int64_t>() + 6);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, ShippedScenarioTest, testing::ValuesIn(ShippedScenarioNames()),
                         [](const testing::TestParamInfo<std::string>& param_info) {
                           return param_info.param;
                         });

// A run whose checks partly fail exits 1 and names exactly the failing ones. (Ideal for 5 s
// cannot reach its 150 fused positions per joint; its accuracy and sync checks still pass.)
TEST(ScenarioTest, AFailingRunNamesExactlyItsFailingChecks) {
  const std::string out = OutDir("failing_checks");
  const CommandResult run =
      RunTrigait("run " + Scenario("ideal.yaml") + " --duration 5 --out " + out);
  EXPECT_EQ(run.exit_status, 1) << run.output;
  EXPECT_NE(run.output.find("check failed: fused positions per joint = "), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("  FAIL  fused positions per joint"), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("check failed: trilateration recovers"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("  pass  trilateration recovers the joint centres"), std::string::npos)
      << run.output;
}

TEST(ScenarioTest, SameSeedSameResultsOtherSeedOtherResults) {
  const std::string out_a = OutDir("determinism_a");
  const std::string out_b = OutDir("determinism_b");
  const std::string out_c = OutDir("determinism_c");
  const std::string walk = "run " + Scenario("paper_walk.yaml") + " --duration 4 ";
  RunTrigait(walk + "--seed 7 --out " + out_a);
  RunTrigait(walk + "--seed 7 --out " + out_b);
  RunTrigait(walk + "--seed 8 --out " + out_c);
  const nlohmann::json a = WithoutWallClock(ReadJson(out_a + "/results.json"));
  const nlohmann::json b = WithoutWallClock(ReadJson(out_b + "/results.json"));
  const nlohmann::json c = WithoutWallClock(ReadJson(out_c + "/results.json"));
  ASSERT_TRUE(a.contains("accuracy"));
  EXPECT_EQ(a.dump(), b.dump()) << "seed 7 twice gave different results";
  EXPECT_NE(a["accuracy"].dump(), c["accuracy"].dump()) << "seeds 7 and 8 gave equal accuracy";
  EXPECT_NE(a["trace_hash"], c["trace_hash"]);
}

// --threads changes the wall time alone: the results and every row are the same for 1, 2 and 3
// threads (frames made ahead on workers, in their own worlds), with whole frames too
// (--save-frames: the frame observer), and without pixels (the render-free mode).
TEST(ScenarioTest, TheResultsDoNotDependOnTheThreadCount) {
  const std::vector<std::pair<std::string, std::string>> runs = {
      {"paper_walk", "run " + Scenario("paper_walk.yaml") + " --duration 6"},
      {"paper_walk_frames", "run " + Scenario("paper_walk.yaml") + " --duration 2 --save-frames"},
      {"ideal", "run " + Scenario("ideal.yaml")}};
  for (const auto& [name, command] : runs) {
    std::vector<std::string> results, trajectories;
    for (const int threads : {1, 2, 3}) {
      const std::string out = OutDir("threads_" + name + "_" + std::to_string(threads));
      RunTrigait(command + " --threads " + std::to_string(threads) + " --out " + out);
      const nlohmann::json run = ReadJson(out + "/results.json");
      ASSERT_TRUE(run.contains("accuracy")) << name << " " << threads;
      results.push_back(WithoutWallClock(run).dump());
      trajectories.push_back(FileText(out + "/trajectories.csv"));
      ASSERT_GT(trajectories.back().size(), 1000u) << name;
      if (name == "paper_walk_frames") {
        // Every saved image the same as with one thread.
        const std::string one =
            std::string(TRIGAIT_TEST_OUT) + "/threads_paper_walk_frames_1/frames/k2";
        int images = 0;
        for (const auto& entry : std::filesystem::directory_iterator(one)) {
          const std::string file = entry.path().filename().string();
          EXPECT_EQ(FileText(out + "/frames/k2/" + file), FileText(entry.path().string())) << file;
          ++images;
        }
        EXPECT_GT(images, 20);
      }
    }
    EXPECT_EQ(results[1], results[0]) << name << ": 2 threads";
    EXPECT_EQ(results[2], results[0]) << name << ": 3 threads";
    EXPECT_EQ(trajectories[1], trajectories[0]) << name << ": 2 threads";
    EXPECT_EQ(trajectories[2], trajectories[0]) << name << ": 3 threads";
  }
}

// --figures-only: results.json with the same figures as a run with its rows, no CSV file (an
// earlier run's removed from the folder), files.*.written false and the rows still counted; a
// thread count outside 1-64 is bad input.
TEST(ScenarioTest, FiguresOnlyWritesTheSameFiguresWithoutRows) {
  const std::string with_rows = OutDir("figures_with_rows");
  const std::string figures = OutDir("figures_only");
  const std::string run = "run " + Scenario("ideal.yaml");
  ASSERT_EQ(RunTrigait(run + " --out " + with_rows).exit_status, 0);
  std::filesystem::create_directories(figures);
  std::ofstream(figures + "/trajectories.csv") << "an earlier run's rows\n";
  const CommandResult only = RunTrigait(run + " --figures-only --out " + figures);
  ASSERT_EQ(only.exit_status, 0) << only.output;
  EXPECT_NE(only.output.find("no CSV files"), std::string::npos);
  for (const char* file : {"trajectories.csv", "timing.csv", "sync.csv"}) {
    EXPECT_FALSE(std::filesystem::exists(figures + "/" + file)) << file;
    EXPECT_TRUE(std::filesystem::exists(with_rows + "/" + file)) << file;
  }
  nlohmann::json a = WithoutWallClock(ReadJson(with_rows + "/results.json"));
  nlohmann::json b = WithoutWallClock(ReadJson(figures + "/results.json"));
  EXPECT_EQ(b["files"]["trajectories"]["written"], false);
  EXPECT_EQ(a["files"]["trajectories"]["written"], true);
  EXPECT_EQ(b["files"]["trajectories"]["rows"], a["files"]["trajectories"]["rows"]);
  EXPECT_GT(b["files"]["trajectories"]["rows"].get<int>(), 100);
  a.erase("files");
  b.erase("files");
  EXPECT_EQ(a.dump(), b.dump());
  for (const char* bad : {" --threads 0", " --threads 65"}) {
    EXPECT_EQ(RunTrigait(run + bad + " --out " + figures).exit_status, 2) << bad;
  }
}

// The simulated body tracker's calibration (issue 6): paper_walk with the tracker's own joint
// depth, so only the tracker's errors (and the three slots' timing) separate a single sensor
// from the truth. A real tracker is not exact (at least 20 mm), nor worse than 150 mm (seeds
// 1-4 measured 107-131 mm per sensor). paper_static's single sensors, 14-28 mm, are checks of
// its own file.
TEST(ScenarioTest, TheSimulatedTrackerIsCalibrated) {
  const std::string out = OutDir("tracker_calibration");
  const CommandResult run =
      RunTrigait("run " + Scenario("paper_walk.yaml") +
                 " --set measurement.depth_source=tracker_joint --out " + out);
  const nlohmann::json results = ReadJson(out + "/results.json");
  ASSERT_TRUE(results.contains("accuracy")) << run.output;
  for (const char* sensor : {"single_k1", "single_k2", "single_k3"}) {
    const double rmse_mm = results["accuracy"][sensor]["rmse_mm"].get<double>();
    EXPECT_GE(rmse_mm, 20.0) << sensor;
    EXPECT_LE(rmse_mm, 150.0) << sensor;
  }
}

// Calibration from the walk (issue 7's target): paper_walk with mounting errors of 100 mm and
// 3 deg on k2 and k3 (k1 the reference): every sensor's position within 20 mm and its angle
// within 0.5 deg of the truth (seed 1 measured: 15.2 and 4.7 mm, 0.11 deg; k1 1.4 mm from its
// floor); the fragment names the file, and a rig told that calibration runs.
TEST(ScenarioTest, CalibrateFindsMountingErrorsFromTheWalk) {
  const std::string out = OutDir("calibrate");
  const std::string errors =
      " --set 'rig.sensors[1].mounting_error={position_m: [0.06, -0.08, 0.0], yaw_deg: 3.0}'"
      " --set 'rig.sensors[2].mounting_error={position_m: [-0.08, 0.0, 0.06], pitch_deg: 2.2, "
      "roll_deg: -2.2, yaw_deg: -1.2}'";
  const CommandResult run =
      RunTrigait("calibrate " + Scenario("paper_walk.yaml") + errors + " --out " + out);
  ASSERT_EQ(run.exit_status, 0) << run.output;
  const nlohmann::json calibration = ReadJson(out + "/calibration.json");
  ASSERT_TRUE(calibration.contains("error")) << run.output;
  EXPECT_EQ(calibration["reference"], "k1");
  for (const char* sensor : {"k1", "k2", "k3"}) {
    const nlohmann::json& error = calibration["error"][sensor];
    EXPECT_LE(error["position_mm"].get<double>(), 20.0) << sensor << run.output;
    EXPECT_LE(error["angle_deg"].get<double>(), 0.5) << sensor << run.output;
    for (const char* key : {"yaw_deg", "pitch_deg", "roll_deg", "position_m"}) {
      EXPECT_TRUE(calibration["sensors"][sensor].contains(key)) << sensor << " " << key;
    }
  }
  // The scenario's own calibration was off by the mounting errors.
  EXPECT_NEAR(calibration["given_error"]["k2"]["position_mm"].get<double>(), 100.0, 0.01);
  EXPECT_NEAR(calibration["given_error"]["k2"]["angle_deg"].get<double>(), 3.0, 0.01);
  std::ifstream fragment(out + "/calibration.yaml");
  std::stringstream text;
  text << fragment.rdbuf();
  EXPECT_NE(text.str().find("calibration: /"), std::string::npos) << text.str();
  // The rig with that calibration: a short run passes the multiview bound it fails without.
  const std::string json_path = out + "/calibration.json";
  const CommandResult with =
      RunTrigait("run " + Scenario("paper_walk.yaml") + errors +
                 " --duration 8 --set rig.calibration=" + json_path + " --out " + out + "/with");
  const CommandResult without = RunTrigait("run " + Scenario("paper_walk.yaml") + errors +
                                           " --duration 8 --out " + out + "/without");
  const nlohmann::json with_results = ReadJson(out + "/with/results.json");
  const nlohmann::json without_results = ReadJson(out + "/without/results.json");
  ASSERT_TRUE(with_results.contains("accuracy")) << with.output;
  ASSERT_TRUE(without_results.contains("accuracy")) << without.output;
  EXPECT_LT(with_results["accuracy"]["multiview"]["rmse_mm"].get<double>(), 70.0) << with.output;
  EXPECT_GT(without_results["accuracy"]["multiview"]["rmse_mm"].get<double>(), 120.0)
      << without.output;
}

// Issue 7's target "with a 4th sensor multiview is no worse than with three": paper_walk for
// 20 s as shipped and with rig5_walk's k4 added by --set (measured: 52.6 and 46.9 mm overall;
// per joint the worst is knee_left, 53.9 and 54.2 mm: bound 5 % per joint; over the full 62 s
// 50.5 and 44.1 mm, every joint better).
TEST(ScenarioTest, AFourthSensorMakesMultiviewNoWorse) {
  const std::string k4 =
      " --set 'rig.sensors[3]={name: k4, position_m: [-0.4, 3.0, 2.2], yaw_deg: 335.56, "
      "pitch_deg: -28.0, device: {drift_ppm: 15.0, clock_offset_s: 2.9}}'";
  const std::string three_out = OutDir("three_sensors");
  const std::string four_out = OutDir("four_sensors");
  const CommandResult three =
      RunTrigait("run " + Scenario("paper_walk.yaml") + " --duration 20 --out " + three_out);
  const CommandResult four = RunTrigait("run " + Scenario("paper_walk.yaml") + " --duration 20" +
                                        k4 + " --out " + four_out);
  const nlohmann::json a = ReadJson(three_out + "/results.json");
  const nlohmann::json b = ReadJson(four_out + "/results.json");
  ASSERT_TRUE(a.contains("accuracy")) << three.output;
  ASSERT_TRUE(b.contains("accuracy")) << four.output;
  ASSERT_TRUE(b["accuracy"].contains("tracker_k4")) << four.output;
  EXPECT_LE(b["accuracy"]["multiview"]["rmse_mm"].get<double>(),
            a["accuracy"]["multiview"]["rmse_mm"].get<double>());
  for (const auto& [joint, figures] : a["accuracy"]["multiview"]["per_joint"].items()) {
    EXPECT_LE(b["accuracy"]["multiview"]["per_joint"][joint]["rmse_mm"].get<double>(),
              1.05 * figures["rmse_mm"].get<double>())
        << joint;
  }
}

// A reference that is no sensor is bad input (exit 2) before any run.
TEST(ScenarioTest, CalibrateRefusesAnUnknownReference) {
  const CommandResult run = RunTrigait("calibrate " + Scenario("paper_walk.yaml") +
                                       " --duration 1 --reference k9 --out " + OutDir("cal_ref"));
  EXPECT_EQ(run.exit_status, 2) << run.output;
  EXPECT_NE(run.output.find("no sensor is named 'k9'"), std::string::npos) << run.output;
}

// --save-frames: every rendered frame of every sensor as a 16-bit depth PNG and a preview, as
// many as results.json counts (and frames_rendered); without the flag, no frames folder.
TEST(ScenarioTest, SaveFramesWritesEveryRenderedFrame) {
  const std::string out = OutDir("save_frames");
  const CommandResult run = RunTrigait("run " + Scenario("paper_static.yaml") +
                                       " --duration 1 --save-frames --out " + out);
  const nlohmann::json results = ReadJson(out + "/results.json");
  ASSERT_TRUE(results["files"].contains("frames")) << run.output;
  const auto saved = results["files"]["frames"]["saved"].get<std::uint64_t>();
  EXPECT_EQ(results["files"]["frames"]["lost"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(saved, results["frames_rendered"].get<std::uint64_t>());
  std::uint64_t depth_files = 0, previews = 0;
  for (const char* sensor : {"k1", "k2", "k3"}) {
    std::uint64_t of_sensor = 0;
    for (const auto& entry : std::filesystem::directory_iterator(out + "/frames/" + sensor)) {
      const std::string file = entry.path().filename().string();
      (file.find("_preview") == std::string::npos ? depth_files : previews) += 1;
      ++of_sensor;
    }
    EXPECT_GT(of_sensor, 10u) << sensor;
  }
  EXPECT_EQ(depth_files, saved);
  EXPECT_EQ(previews, saved);
  const std::string plain = OutDir("no_frames");
  RunTrigait("run " + Scenario("paper_static.yaml") + " --duration 1 --out " + plain);
  EXPECT_FALSE(std::filesystem::exists(plain + "/frames"));
  EXPECT_FALSE(ReadJson(plain + "/results.json")["files"].contains("frames"));
}

struct BadScenario {
  const char* file;
  const char* expected_text;  // what the message must name
};

// Prints a case by its file name in test logs.
void PrintTo(const BadScenario& bad, std::ostream* os) { *os << bad.file; }

class BadScenarioTest : public testing::TestWithParam<BadScenario> {};

TEST_P(BadScenarioTest, ExitsTwoNamingTheProblem) {
  const BadScenario bad = GetParam();
  const std::string path = std::string(TRIGAIT_SOURCE_DIR) + "/tests/scenario/bad/" + bad.file;
  const std::string out = OutDir(std::string("bad_") + bad.file);
  const CommandResult run = RunTrigait("run " + path + " --out " + out);
  EXPECT_EQ(run.exit_status, 2) << run.output;
  EXPECT_NE(run.output.find(bad.file), std::string::npos)
      << "the message must name the file: " << run.output;
  EXPECT_NE(run.output.find(bad.expected_text), std::string::npos) << run.output;
}

INSTANTIATE_TEST_SUITE_P(
    Files, BadScenarioTest,
    testing::Values(BadScenario{"unknown_key.yaml",
                                ":8: 'network.link.dealy_ms_jitter': unknown key"},
                    BadScenario{"wrong_type.yaml", ":2: 'duration_s': expected a number"},
                    BadScenario{"collinear.yaml", "collinear"},
                    BadScenario{"not_planar.yaml", "not on one horizontal plane"},
                    BadScenario{"too_far.yaml", "apart"},
                    BadScenario{"malformed.yaml", "not valid YAML"},
                    BadScenario{"missing_clip.yaml", "no_such_clip.bvh"},
                    BadScenario{"unknown_metric.yaml", "accuracy.trilateraton.rmse_mm"}),
    [](const testing::TestParamInfo<BadScenario>& param_info) {
      std::string name = param_info.param.file;
      return name.substr(0, name.find('.'));
    });

// A check on a metric the scenario can have but the run did not measure fails (exit 1) and
// says so; results.json is written all the same.
TEST(ScenarioTest, AnUnmeasuredMetricFailsItsCheck) {
  const std::string out = OutDir("unmeasured");
  const CommandResult run = RunTrigait("run " + std::string(TRIGAIT_SOURCE_DIR) +
                                       "/tests/scenario/unmeasured_metric.yaml --out " + out);
  EXPECT_EQ(run.exit_status, 1) << run.output;
  EXPECT_NE(run.output.find("trilateration accuracy: this run did not measure "
                            "accuracy.trilateration.rmse_mm"),
            std::string::npos)
      << run.output;
  const nlohmann::json results = ReadJson(out + "/results.json");
  ASSERT_TRUE(results.contains("checks")) << run.output;
  EXPECT_TRUE(results["checks"][0]["value"].is_null());
  EXPECT_FALSE(results["checks"][0]["pass"].get<bool>());
}

// Ctrl-C (SIGINT) during a run: it stops, writes what it simulated (marked interrupted) and
// exits 130. The signal is sent once the run has started (its trajectories.csv.partial exists),
// twice at once, as `timeout` does (to the command and to its process group): the same
// request, which must not kill the run.
TEST(ScenarioTest, AnInterruptedRunKeepsWhatItSimulated) {
  const std::string out = OutDir("interrupted");
  std::filesystem::create_directories(out);
  const CommandResult run = trigait_test::RunShell(
      "(" + std::string(TRIGAIT_BINARY) + " run " + Scenario("paper_walk.yaml") + " --out " + out +
      " & pid=$!; for i in $(seq 1200); do [ -e " + out +
      "/trajectories.csv.partial ] && break; sleep 0.05; done; kill -INT $pid; kill -INT $pid; "
      "wait $pid)");
  EXPECT_EQ(run.exit_status, 130) << run.output;
  EXPECT_NE(run.output.find("interrupted: the results cover"), std::string::npos) << run.output;
  const nlohmann::json results = ReadJson(out + "/results.json");
  ASSERT_TRUE(results.contains("interrupted")) << run.output;
  EXPECT_TRUE(results["interrupted"].get<bool>());
  EXPECT_LT(results["simulated_s"].get<double>(), 62.0);
  // What it simulated is in the files, renamed to their names.
  EXPECT_TRUE(std::filesystem::exists(out + "/trajectories.csv"));
  EXPECT_FALSE(std::filesystem::exists(out + "/trajectories.csv.partial"));
  EXPECT_EQ(LineCount(out + "/trajectories.csv"),
            results["files"]["trajectories"]["rows"].get<std::int64_t>() + 1);
}

// A row that cannot be written (here the disk is "full": trajectories.csv.partial is
// /dev/full) is counted in results.json and fails the run, naming the file and the reason.
TEST(ScenarioTest, RowsThatCannotBeWrittenFailTheRun) {
  const std::string out = OutDir("disk_full");
  std::filesystem::create_directories(out);
  std::filesystem::create_symlink("/dev/full", out + "/trajectories.csv.partial");
  const CommandResult run =
      RunTrigait("run " + Scenario("ideal.yaml") + " --duration 2 --out " + out);
  EXPECT_EQ(run.exit_status, 1) << run.output;
  EXPECT_NE(run.output.find("rows could not be written"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("LOST ROWS:"), std::string::npos) << run.output;
  const nlohmann::json results = ReadJson(out + "/results.json");
  ASSERT_TRUE(results.contains("files")) << run.output;
  // Every row of trajectories.csv is lost, and only those (2 s of the ideal rig make estimates).
  const auto rows = results["files"]["trajectories"]["rows"].get<std::int64_t>();
  ASSERT_GT(rows, 0);
  EXPECT_EQ(rows, results["server"]["estimates"].get<std::int64_t>());
  EXPECT_EQ(results["files"]["trajectories"]["lost"].get<std::int64_t>(), rows);
  EXPECT_EQ(results["lost_rows"].get<std::int64_t>(), rows);
  EXPECT_NE(
      results["files"]["trajectories"]["error"].get<std::string>().find("No space left on device"),
      std::string::npos);
  EXPECT_EQ(results["files"]["timing"]["lost"].get<int>(), 0);
  EXPECT_EQ(results["files"]["sync"]["lost"].get<int>(), 0);
}

// A run's memory does not grow with its estimates: a cheap rig (ideal, 64 x 53 images) run ten
// times longer (12 s and 120 s) peaks at the same memory within the allocator's noise, and
// keeps every estimate in trajectories.csv. Measured: 86.4 and 91.2 MB (runs of 6-90 s vary
// between 86 and 91 MB); the code that held the estimates in memory, 87.4 and 107.0 MB (+19.5
// MB for the 42,000 more estimates). Bound: 10 MB.
TEST(ScenarioTest, ALongRunKeepsEveryEstimateInFlatMemory) {
  std::string small_images;
  for (int k = 0; k < 3; ++k) {
    small_images += " --set 'rig.sensors[" + std::to_string(k) +
                    "].intrinsics={width_px: 64, height_px: 53, fx_px: 45.68, fy_px: 45.68, "
                    "cx_px: 31.86, cy_px: 25.67}'";
  }
  const auto peak_kb = [&](double duration_s, const std::string& out) {
    return trigait_test::PeakMemoryKb("run " + Scenario("ideal.yaml") + small_images +
                                      " --duration " + std::to_string(duration_s) + " --out " +
                                      out);
  };
  const std::string short_out = OutDir("flat_memory_short");
  const std::string long_out = OutDir("flat_memory_long");
  const long short_kb = peak_kb(12.0, short_out);
  const long long_kb = peak_kb(120.0, long_out);
  ASSERT_GT(short_kb, 0);
  const nlohmann::json results = ReadJson(long_out + "/results.json");
  const auto estimates = results["server"]["estimates"].get<std::int64_t>();
  EXPECT_GT(estimates, 40'000);
  EXPECT_EQ(LineCount(long_out + "/trajectories.csv"), estimates + 1);
  EXPECT_LT(long_kb, short_kb + 10 * 1024)
      << "peak " << short_kb << " KB for 12 s, " << long_kb << " KB for 120 s";
}

// --set changes a scenario value for one invocation; a bad one is bad input (exit 2).
TEST(ScenarioTest, SetOverridesAScenarioValue) {
  const std::string out = OutDir("set");
  const CommandResult run = RunTrigait("run " + Scenario("ideal.yaml") +
                                       " --duration 1 --set seed=5 --set "
                                       "sensor_model.depth_noise=true --out " +
                                       out);
  // Not bad input: it runs, and 1 s of the ideal rig fails only its fused-positions check.
  EXPECT_EQ(run.exit_status, 1) << run.output;
  const nlohmann::json results = ReadJson(out + "/results.json");
  EXPECT_EQ(results["seed"].get<int>(), 5) << run.output;
  // The run warns about a geometry the trilateration cannot use (here: the wrong side).
  const CommandResult above = RunTrigait("run " + Scenario("ideal.yaml") +
                                         " --duration 1 --set rig.point_side=above --out " + out);
  EXPECT_NE(above.output.find("warning: hip_left reaches"), std::string::npos) << above.output;
  const CommandResult bad =
      RunTrigait("check " + Scenario("paper_walk.yaml") + " --set 'rig.sensors[0].pitch_deg=95'");
  EXPECT_EQ(bad.exit_status, 2) << bad.output;
  EXPECT_NE(bad.output.find("'rig.sensors[0].pitch_deg': must be between -89 and 89, got 95 "
                            "(given with --set)"),
            std::string::npos)
      << bad.output;
}

TEST(ScenarioTest, CheckValidatesWithoutRunning) {
  // The points each scene tracks: the walk's six joints, the static board's target.
  const std::vector<std::string> joints = {"ankle_left", "ankle_right", "hip_left",
                                           "hip_right",  "knee_left",   "knee_right"};
  const std::map<std::string, std::vector<std::string>> points = {{"paper_walk.yaml", joints},
                                                                  {"paper_walk_level.yaml", joints},
                                                                  {"paper_static.yaml", {"target"}},
                                                                  {"ideal.yaml", joints},
                                                                  {"rig5_walk.yaml", joints}};
  for (const auto& [name, expected_points] : points) {
    const CommandResult ok = RunTrigait("check " + Scenario(name));
    EXPECT_EQ(ok.exit_status, 0) << ok.output;
    EXPECT_NE(ok.output.find(": ok ("), std::string::npos) << ok.output;
    EXPECT_NE(ok.output.find("geometry preview"), std::string::npos) << ok.output;
    // --json: the same preview for scripts.
    const CommandResult json = RunTrigait("check " + Scenario(name) + " --json");
    EXPECT_EQ(json.exit_status, 0) << json.output;
    const nlohmann::json parsed = nlohmann::json::parse(json.output, nullptr, false);
    ASSERT_FALSE(parsed.is_discarded()) << json.output;
    std::vector<std::string> previewed;
    for (const auto& [point, figures] : parsed["geometry_preview"]["points"].items()) {
      previewed.push_back(point);
    }
    EXPECT_EQ(previewed, expected_points) << json.output;
  }
  // The scene is checked too: a missing clip is found without a run.
  const CommandResult bad = RunTrigait("check " + std::string(TRIGAIT_SOURCE_DIR) +
                                       "/tests/scenario/bad/missing_clip.yaml");
  EXPECT_EQ(bad.exit_status, 2) << bad.output;
  EXPECT_NE(bad.output.find("missing_clip.yaml:9: 'scene'"), std::string::npos) << bad.output;
}

// `trigait compare`: 0 for identical results, 1 for a regression (named), 2 for bad input.
TEST(ScenarioTest, CompareExitsZeroOneOrTwo) {
  const std::string baseline = Scenario("baselines/paper_walk.json");
  const std::string out = OutDir("compare");
  std::filesystem::create_directories(out);

  const CommandResult same = RunTrigait("compare " + baseline + " " + baseline + " --json " + out +
                                        "/same.json --junit " + out + "/same.xml");
  EXPECT_EQ(same.exit_status, 0) << same.output;
  EXPECT_NE(same.output.find(" 0 regressed"), std::string::npos) << same.output;
  EXPECT_NE(same.output.find("no regression"), std::string::npos) << same.output;
  const nlohmann::json same_json = ReadJson(out + "/same.json");
  EXPECT_EQ(same_json["counts"]["identical"].get<std::size_t>(), same_json["metrics"].size());
  EXPECT_TRUE(std::filesystem::exists(out + "/same.xml"));

  // The filtered method's error 5 % worse.
  nlohmann::json worse = ReadJson(baseline);
  worse["accuracy"]["filtered"]["rmse_mm"] =
      worse["accuracy"]["filtered"]["rmse_mm"].get<double>() * 1.05;
  std::ofstream(out + "/worse.json") << worse.dump(2);
  const CommandResult regressed =
      RunTrigait("compare " + baseline + " " + out + "/worse.json --junit " + out + "/worse.xml");
  EXPECT_EQ(regressed.exit_status, 1) << regressed.output;
  EXPECT_NE(regressed.output.find("regression: accuracy.filtered.rmse_mm regressed"),
            std::string::npos)
      << regressed.output;
  const std::string junit_text = FileText(out + "/worse.xml");
  EXPECT_NE(junit_text.find("type=\"regression\""), std::string::npos);
  // A looser rule in a tolerances file lets it through.
  std::ofstream(out + "/loose.yaml") << "rules:\n  - metric: accuracy.filtered.rmse_mm\n"
                                        "    better: lower\n    rel: 0.1\n";
  const CommandResult loose = RunTrigait("compare " + baseline + " " + out +
                                         "/worse.json --tolerances " + out + "/loose.yaml");
  EXPECT_EQ(loose.exit_status, 0) << loose.output;

  // Bad input: a missing file, a broken one, a bad rule, another scenario's results.
  std::ofstream(out + "/broken.json") << "{\"scenario\": ";
  std::ofstream(out + "/bad_rule.yaml") << "rules:\n  - metric: a\n    better: sideways\n";
  nlohmann::json other = ReadJson(baseline);
  other["scenario"] = "ideal";
  std::ofstream(out + "/other.json") << other.dump();
  const std::vector<std::pair<std::string, std::string>> bad = {
      {baseline + " /nonexistent/results.json", "/nonexistent/results.json"},
      {baseline + " " + out + "/broken.json", "broken.json: not valid JSON"},
      {baseline + " " + baseline + " --tolerances " + out + "/bad_rule.yaml", "bad_rule.yaml:3"},
      {baseline + " " + out + "/other.json", "of scenario 'paper_walk'"},
  };
  for (const auto& [arguments, expected] : bad) {
    const CommandResult result = RunTrigait("compare " + arguments);
    EXPECT_EQ(result.exit_status, 2) << arguments << "\n" << result.output;
    EXPECT_NE(result.output.find(expected), std::string::npos) << result.output;
  }
}

// A bad baseline fails a run at once (exit 2), before it simulates anything.
TEST(ScenarioTest, ABadBaselineExitsTwoBeforeRunning) {
  const std::string out = OutDir("bad_baseline");
  const CommandResult missing = RunTrigait("run " + Scenario("paper_walk.yaml") + " --out " + out +
                                           " --baseline /nonexistent/results.json");
  EXPECT_EQ(missing.exit_status, 2) << missing.output;
  EXPECT_NE(missing.output.find("/nonexistent/results.json"), std::string::npos) << missing.output;
  const CommandResult other = RunTrigait("run " + Scenario("paper_walk.yaml") + " --out " + out +
                                         " --baseline " + Scenario("baselines/ideal.json"));
  EXPECT_EQ(other.exit_status, 2) << other.output;
  EXPECT_NE(other.output.find("of scenario 'ideal'"), std::string::npos) << other.output;
  EXPECT_FALSE(std::filesystem::exists(out + "/results.json")) << "it ran anyway";
}

// The browser a test opens reports in: Debian's chromium (its headless shell, or the browser).
std::string HeadlessBrowser() {
  for (const char* name : {"chromium-headless-shell", "chromium"}) {
    const CommandResult which = trigait_test::RunShell(std::string("command -v ") + name);
    if (which.exit_status == 0) return name;
  }
  return "";
}

// The report's <body> as a real browser has it once the page loaded (its script counts the
// images that loaded into data-images-loaded).
std::string RenderedBody(const std::string& report_path) {
  const std::string browser = HeadlessBrowser();
  if (browser.empty()) {
    ADD_FAILURE() << "no chromium-headless-shell or chromium (scripts/setup installs it)";
    return "";
  }
  const CommandResult dom = trigait_test::RunShell(
      browser +
      " --headless --no-sandbox --disable-gpu --virtual-time-budget=10000 --dump-dom "
      "file://" +
      report_path + " 2>/dev/null");
  const std::size_t body = dom.output.find("<body");
  if (body == std::string::npos) return dom.output.substr(0, 300);
  return dom.output.substr(body, dom.output.find('>', body) - body + 1);
}

// `trigait report`: a run's report.html, opened in a headless browser, renders with every image
// loaded; a --figures-only run's has its tables and the plan; a malformed row is named.
TEST(ScenarioTest, TheReportRendersInABrowserWithEveryImage) {
  const std::string out = OutDir("report");
  const CommandResult run =
      RunTrigait("run " + Scenario("paper_walk.yaml") + " --duration 12 --out " + out);
  ASSERT_TRUE(std::filesystem::exists(out + "/trajectories.csv")) << run.output;
  const CommandResult report = RunTrigait("report " + out);
  ASSERT_EQ(report.exit_status, 0) << report.output;
  const std::string page = FileText(out + "/report.html");
  for (const char* section :
       {"Checks", "Accuracy against ground truth", "Gait", "Beside the paper", "<h2>Motion</h2>",
        "gait cycle (s)", "Plan of the rig", "Trajectories against the ground truth",
        "Error over time", "Timing", "Clock synchronization"}) {
    EXPECT_NE(page.find(section), std::string::npos) << section;
  }
  EXPECT_EQ(page.find("src=\"http"), std::string::npos) << "not self-contained";
  // 1 plan + 6 joints + error over time + histograms + 2 timing + sync = 12 images.
  const std::string body = RenderedBody(out + "/report.html");
  EXPECT_NE(body.find("data-images=\"12\""), std::string::npos) << body;
  EXPECT_NE(body.find("data-images-loaded=\"12\""), std::string::npos) << body;

  // A run without rows: the tables and the plan.
  const std::string figures_only = OutDir("report_figures_only");
  static_cast<void>(RunTrigait("run " + Scenario("paper_walk.yaml") +
                               " --duration 3 --figures-only --report --out " + figures_only));
  const std::string small_body = RenderedBody(figures_only + "/report.html");
  EXPECT_NE(small_body.find("data-images-loaded=\"1\""), std::string::npos) << small_body;

  // A malformed row: exit 2 naming the file and line; no report.html left half-written.
  std::filesystem::remove(out + "/report.html");
  std::ofstream(out + "/timing.csv", std::ios::app) << "k1,1,2\n";
  const CommandResult bad = RunTrigait("report " + out);
  EXPECT_EQ(bad.exit_status, 2) << bad.output;
  EXPECT_NE(bad.output.find("timing.csv:"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(out + "/report.html"));
  const CommandResult missing = RunTrigait("report /nonexistent/run");
  EXPECT_EQ(missing.exit_status, 2) << missing.output;
  EXPECT_NE(missing.output.find("/nonexistent/run"), std::string::npos) << missing.output;
}

TEST(ScenarioTest, MissingScenarioFileExitsTwo) {
  const CommandResult run = RunTrigait("run /nonexistent/walk.yaml --out " + OutDir("missing"));
  EXPECT_EQ(run.exit_status, 2) << run.output;
  EXPECT_NE(run.output.find("/nonexistent/walk.yaml"), std::string::npos) << run.output;
}

TEST(ScenarioTest, AnUnusableOutputFolderExitsTwoBeforeRunning) {
  const std::string file = std::string(TRIGAIT_TEST_OUT) + "/a_file";
  std::filesystem::create_directories(TRIGAIT_TEST_OUT);
  std::ofstream(file) << "x";
  const CommandResult run =
      RunTrigait("run " + Scenario("paper_walk.yaml") + " --out " + file + "/sub");
  EXPECT_EQ(run.exit_status, 2) << run.output;
  EXPECT_NE(run.output.find("--out"), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("real-time factor"), std::string::npos) << "it ran anyway";
}

TEST(ScenarioTest, BadOptionExitsTwo) {
  const CommandResult run = RunTrigait("run " + Scenario("ideal.yaml") + " --duration -5");
  EXPECT_EQ(run.exit_status, 2) << run.output;
  EXPECT_NE(run.output.find("--duration"), std::string::npos) << run.output;
}

// `trigait sweep`: the smoke study's 6 points, 3 of them a tilt the loader refuses (recorded
// with the loader's message; the sweep goes on); a point's results are those of the same run
// made by hand; a second run of the sweep runs nothing again, and a larger sweep only its new
// points (the SQLite store).
TEST(ScenarioTest, ASweepRunsResumesAndRecordsBadPoints) {
  const std::string out = OutDir("sweep_smoke");
  const CommandResult sweep =
      RunTrigait("sweep " + Scenario("sweeps/smoke.yaml") + " --out " + out + " --jobs 2");
  ASSERT_EQ(sweep.exit_status, 0) << sweep.output;
  EXPECT_NE(sweep.output.find("6 points, 6 done (0 from an earlier run), 3 with an error"),
            std::string::npos)
      << sweep.output;
  const nlohmann::json result = ReadJson(out + "/sweep.json");
  ASSERT_EQ(result["points"].size(), 6u);
  for (const nlohmann::json& point : result["points"]) {
    const bool refused = point["values"]["pitch_deg"].get<double>() < -90.0;
    EXPECT_EQ(point["status"], refused ? "error" : "done") << point.dump();
    if (refused) {
      EXPECT_NE(point["error"].get<std::string>().find("must be between -89 and 89, got -95"),
                std::string::npos)
          << point.dump();
    } else {
      EXPECT_TRUE(point["metrics"]["accuracy.multiview.rmse_mm"].is_number()) << point.dump();
    }
  }
  EXPECT_NE(FileText(out + "/sweep.csv").find("id,height_m,pitch_deg,seed,status,"),
            std::string::npos);
  // Its maps (tools/sweep_report.py): a curve per metric over the one height that varies among
  // the done points (the refused tilt has none), the best points, the refused ones; it renders
  // in a browser with every image loaded.
  const std::string report = FileText(out + "/report.html");
  EXPECT_NE(report.find("<h2>accuracy.multiview.rmse_mm</h2>"), std::string::npos);
  EXPECT_NE(report.find("Best points (lowest first)"), std::string::npos);
  EXPECT_NE(report.find("Points with an error"), std::string::npos);
  const std::string body = RenderedBody(out + "/report.html");
  EXPECT_NE(body.find("data-images=\"4\""), std::string::npos) << body;
  EXPECT_NE(body.find("data-images-loaded=\"4\""), std::string::npos) << body;
  // Point 2 (2.2 m, -28 deg) by hand: the same results.json, wall-clock fields aside.
  const std::string by_hand = OutDir("sweep_by_hand");
  std::string sets;
  for (const auto& [k, x] :
       {std::pair<int, const char*>{0, "0.0, 0.0"}, {1, "3.6, 0.0"}, {2, "1.8, 4.6"}}) {
    sets += " --set 'rig.sensors[" + std::to_string(k) + "].position_m=[" + x + ", 2.2]'" +
            " --set 'rig.sensors[" + std::to_string(k) + "].pitch_deg=-28'";
  }
  static_cast<void>(RunTrigait("run " + Scenario("paper_walk.yaml") + sets + " --out " + by_hand +
                               " --duration 5 --figures-only --threads 1"));
  EXPECT_EQ(WithoutWallClock(ReadJson(out + "/points/2/results.json")),
            WithoutWallClock(ReadJson(by_hand + "/results.json")));

  // Again: nothing to run. A larger sweep (one more height): only its two new points.
  const CommandResult again =
      RunTrigait("sweep " + Scenario("sweeps/smoke.yaml") + " --out " + out);
  EXPECT_NE(again.output.find("6 done (6 from an earlier run)"), std::string::npos) << again.output;
  const std::string larger = out + "/larger.yaml";
  std::string text = FileText(Scenario("sweeps/smoke.yaml"));
  text.replace(text.find("base: ../paper_walk.yaml"), 24, "base: " + Scenario("paper_walk.yaml"));
  text.replace(text.find("[1.8, 2.2, 2.6]"), 15, "[1.8, 2.2, 2.6, 3.0]");
  std::ofstream(larger) << text;
  const CommandResult more = RunTrigait("sweep " + larger + " --out " + out);
  EXPECT_NE(more.output.find("8 points, 8 done (6 from an earlier run), 4 with an error"),
            std::string::npos)
      << more.output;
  // A bad sweep file: exit 2, naming it.
  std::ofstream(out + "/bad.yaml") << "base: nowhere.yaml\nparameters: [{name: a, values: [1]}]\n";
  const CommandResult bad = RunTrigait("sweep " + out + "/bad.yaml --out " + out + "/bad");
  EXPECT_EQ(bad.exit_status, 2) << bad.output;
  EXPECT_NE(bad.output.find("no scenario file"), std::string::npos) << bad.output;
}

}  // namespace
