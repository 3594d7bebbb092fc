// End-to-end: the trigait binary on the scenario files, as a user or CI runs it.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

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

TEST(ScenarioTest, IdealRecoversTheTrueJointCentres) {
  const std::string out = OutDir("ideal");
  const CommandResult run = RunTrigait("run " + Scenario("ideal.yaml") + " --out " + out);
  ASSERT_EQ(run.exit_status, 0) << run.output;
  const nlohmann::json results = ReadJson(out + "/results.json");
  // The bound: trilateration RMSE < 0.01 mm with every error source off.
  const double rmse_mm = results["accuracy"]["trilateration"]["rmse_mm"].get<double>();
  EXPECT_LT(rmse_mm, 0.01) << run.output;
  for (const char* joint :
       {"hip_left", "hip_right", "knee_left", "knee_right", "ankle_left", "ankle_right"}) {
    EXPECT_GE(results["fused"][joint].get<int>(), 150) << joint;
  }
  EXPECT_EQ(results["rejected_datagrams"].get<int>(), 0);
  EXPECT_TRUE(std::filesystem::exists(out + "/trajectories.csv"));
  EXPECT_TRUE(std::filesystem::exists(out + "/timing.csv"));
}

TEST(ScenarioTest, ShortPaperWalkRunsAndReports) {
  const std::string out = OutDir("paper_walk_10s");
  const CommandResult run =
      RunTrigait("run " + Scenario("paper_walk.yaml") + " --duration 10 --out " + out);
  // 10 s cannot reach the 1000 fused positions of the full scenario: that check fails (1) and
  // is named; everything else is produced.
  ASSERT_EQ(run.exit_status, 1) << run.output;
  EXPECT_NE(run.output.find("fused positions per joint"), std::string::npos) << run.output;
  const nlohmann::json results = ReadJson(out + "/results.json");
  EXPECT_DOUBLE_EQ(results["simulated_s"].get<double>(), 10.0);
  for (const char* method : {"trilateration", "single_k1", "single_k2", "single_k3"}) {
    ASSERT_TRUE(results["accuracy"].contains(method)) << method;
    EXPECT_GT(results["accuracy"][method]["n"].get<int>(), 100) << method;
  }
  EXPECT_GT(results["timing"]["frames"].get<int>(), 400);
  // The tilted rig fuses every joint in nearly every cycle (measured: 163-164 of 164 in 10 s).
  for (const char* joint :
       {"hip_left", "hip_right", "knee_left", "knee_right", "ankle_left", "ankle_right"}) {
    EXPECT_GE(results["fused"][joint].get<int>(), 155) << joint;
  }
  EXPECT_GT(results["realtime_factor"].get<double>(), 0.0);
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
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a.dump(), b.dump()) << "seed 7 twice gave different results";
  EXPECT_NE(a.dump(), c.dump()) << "seeds 7 and 8 gave identical results";
  EXPECT_NE(a["trace_hash"], c["trace_hash"]);
}

TEST(ScenarioTest, PaperStaticBoardIsFused) {
  const std::string out = OutDir("paper_static");
  const CommandResult run = RunTrigait("run " + Scenario("paper_static.yaml") + " --out " + out);
  ASSERT_EQ(run.exit_status, 0) << run.output;
  const nlohmann::json results = ReadJson(out + "/results.json");
  EXPECT_GT(results["fused"]["target"].get<int>(), 150);
  ASSERT_TRUE(results["accuracy"].contains("trilateration"));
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
// exits 130. (`timeout` sends SIGINT twice at once, to the command and to its process group:
// the same request, which must not kill the run.)
TEST(ScenarioTest, AnInterruptedRunKeepsWhatItSimulated) {
  const std::string out = OutDir("interrupted");
  const CommandResult run =
      trigait_test::RunShell("timeout --preserve-status -s INT 3 " + std::string(TRIGAIT_BINARY) +
                             " run " + Scenario("paper_walk.yaml") + " --out " + out);
  EXPECT_EQ(run.exit_status, 130) << run.output;
  EXPECT_NE(run.output.find("interrupted: the results cover"), std::string::npos) << run.output;
  const nlohmann::json results = ReadJson(out + "/results.json");
  ASSERT_TRUE(results.contains("interrupted")) << run.output;
  EXPECT_TRUE(results["interrupted"].get<bool>());
  EXPECT_LT(results["simulated_s"].get<double>(), 62.0);
  EXPECT_TRUE(std::filesystem::exists(out + "/trajectories.csv"));
}

// --set changes a scenario value for one invocation; a bad one is bad input (exit 2).
TEST(ScenarioTest, SetOverridesAScenarioValue) {
  const std::string out = OutDir("set");
  const CommandResult run = RunTrigait("run " + Scenario("ideal.yaml") +
                                       " --duration 1 --set seed=5 --set "
                                       "sensor_model.depth_noise=true --out " +
                                       out);
  EXPECT_NE(run.exit_status, 2) << run.output;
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
  for (const char* name :
       {"paper_walk.yaml", "paper_walk_level.yaml", "paper_static.yaml", "ideal.yaml"}) {
    const CommandResult ok = RunTrigait("check " + Scenario(name));
    EXPECT_EQ(ok.exit_status, 0) << ok.output;
    EXPECT_NE(ok.output.find(": ok ("), std::string::npos) << ok.output;
    EXPECT_NE(ok.output.find("geometry preview"), std::string::npos) << ok.output;
    // --json: the same preview for scripts.
    const CommandResult json = RunTrigait("check " + Scenario(name) + " --json");
    EXPECT_EQ(json.exit_status, 0) << json.output;
    const nlohmann::json parsed = nlohmann::json::parse(json.output, nullptr, false);
    ASSERT_FALSE(parsed.is_discarded()) << json.output;
    EXPECT_FALSE(parsed["geometry_preview"]["points"].empty()) << json.output;
  }
  // The scene is checked too: a missing clip is found without a run.
  const CommandResult bad = RunTrigait("check " + std::string(TRIGAIT_SOURCE_DIR) +
                                       "/tests/scenario/bad/missing_clip.yaml");
  EXPECT_EQ(bad.exit_status, 2) << bad.output;
  EXPECT_NE(bad.output.find("missing_clip.yaml:9: 'scene'"), std::string::npos) << bad.output;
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

}  // namespace
