// The fault scenarios (scenarios/faults/*.yaml) end to end: each passes the checks that encode
// docs/reliability.md's rules, and a fault changes nothing fused before it began.
#include <algorithm>
#include <filesystem>
#include <fstream>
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

// The names of scenarios/faults/*.yaml (a new one is run without an edit here).
std::vector<std::string> FaultScenarioNames() { return trigait_test::ScenarioNamesIn("faults"); }

class FaultScenarioTest : public testing::TestWithParam<std::string> {};

TEST_P(FaultScenarioTest, TheRigSurvivesAndPassesEveryRule) {
  const std::string name = GetParam();
  const std::string out = OutDir("fault_" + name);
  const CommandResult run =
      RunTrigait("run " + Scenario("faults/" + name + ".yaml") + " --figures-only --out " + out);
  ASSERT_EQ(run.exit_status, 0) << run.output;
  const nlohmann::json results = ReadJson(out + "/results.json");
  // Every fault reached, with its record; every check passed.
  ASSERT_TRUE(results.contains("faults")) << run.output;
  for (const auto& fault : results["faults"]) {
    EXPECT_TRUE(fault["reached"].get<bool>()) << fault.dump();
    EXPECT_GE(fault["recovered_after_cycles"].get<int>(), 0) << fault.dump();
    EXPECT_LE(fault["recovered_after_cycles"].get<int>(), 2) << fault.dump();
  }
  for (const auto& check : results["checks"]) EXPECT_TRUE(check["pass"].get<bool>()) << check;
  // The network's books balance: every datagram sent (and every copy) accounted for.
  const auto& n = results["network"];
  EXPECT_EQ(n["sent"].get<std::uint64_t>() + n["duplicated"].get<std::uint64_t>(),
            n["delivered"].get<std::uint64_t>() + n["lost"].get<std::uint64_t>() +
                n["burst_lost"].get<std::uint64_t>() + n["partitioned"].get<std::uint64_t>() +
                n["overflow"].get<std::uint64_t>() + n["undeliverable"].get<std::uint64_t>() +
                n["in_flight"].get<std::uint64_t>())
      << n.dump();
}

INSTANTIATE_TEST_SUITE_P(Faults, FaultScenarioTest, testing::ValuesIn(FaultScenarioNames()),
                         [](const testing::TestParamInfo<std::string>& param_info) {
                           return param_info.param;
                         });

// The rows of a trajectories.csv with a time before `before_s`.
std::vector<std::string> RowsBefore(const std::string& path, double before_s) {
  std::ifstream file(path);
  std::vector<std::string> rows;
  std::string line;
  std::getline(file, line);  // the header
  while (std::getline(file, line)) {
    if (std::stod(line.substr(0, line.find(','))) < before_s) rows.push_back(line);
  }
  return rows;
}

TEST(FaultTest, NothingFusedBeforeAFaultIsLostOrAltered) {
  // The combined scenario, and the same with every fault moved to its last second: the
  // estimates before the first fault (3 s) are the same, row for row.
  const std::string with_faults = OutDir("fault_early");
  const std::string late_faults = OutDir("fault_late");
  const std::string scenario = Scenario("faults/combined.yaml");
  ASSERT_EQ(RunTrigait("run " + scenario + " --out " + with_faults).exit_status, 0);
  std::string moved;
  for (int i = 0; i < 6; ++i) {
    const bool instant = i == 2 || i == 5;  // clock_step, frequency_jump
    const std::string item = " --set faults[" + std::to_string(i) + "]";
    moved +=
        item + (instant ? ".at_s=11.5" : ".start_s=11.5") + (instant ? "" : item + ".end_s=11.9");
  }
  // (Its checks on recovery then fail: the run's exit code says so, the files are written.)
  RunTrigait("run " + scenario + moved + " --out " + late_faults);
  const std::vector<std::string> early = RowsBefore(with_faults + "/trajectories.csv", 2.9);
  const std::vector<std::string> late = RowsBefore(late_faults + "/trajectories.csv", 2.9);
  ASSERT_GT(early.size(), 1000u);
  EXPECT_EQ(early, late);
}

}  // namespace
