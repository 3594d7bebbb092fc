#include "harness/sweep.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "harness/scenario.h"

namespace trigait::harness {
namespace {

std::string WriteSweep(const std::string& name, const std::string& text) {
  const std::string dir = std::filesystem::temp_directory_path() / "trigait_sweep_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/base.yaml") << "rig: {}\n";
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// Points: the product of lists and grids (the last fastest), times the random draws, times the
// seeds; each point's --set values and its key.
TEST(SweepTest, PointsAreTheProductOfTheParameters) {
  const SweepSpec spec = LoadSweep(WriteSweep("grid.yaml", R"(base: base.yaml
seeds: [1, 2]
parameters:
  - {name: height_m, grid: {from: 1.8, to: 2.6, steps: 3}, set: ["a={}", "b=[0, {}]"]}
  - {name: "rig.sensors[0].pitch_deg", values: [-20, -28]}
)"));
  const std::vector<SweepPoint> points = SweepPoints(spec);
  ASSERT_EQ(points.size(), 3u * 2u * 2u);
  EXPECT_EQ(points[0].sets,
            (std::vector<std::string>{"a=1.8", "b=[0, 1.8]", "rig.sensors[0].pitch_deg=-20"}));
  EXPECT_EQ(points[0].seed, 1u);
  EXPECT_EQ(points[1].seed, 2u);
  EXPECT_EQ(points[2].sets.back(), "rig.sensors[0].pitch_deg=-28");
  EXPECT_DOUBLE_EQ(points[4].values[0], 2.2);
  EXPECT_EQ(points.back().sets[0], "a=2.6");
  // Every key different.
  for (std::size_t i = 1; i < points.size(); ++i) EXPECT_NE(points[i].key, points[i - 1].key);
}

// Random parameters: `samples` uniform draws within the range, the same for the same
// random_seed, others for another.
TEST(SweepTest, RandomDrawsAreSeededAndInRange) {
  const std::string text = R"(base: base.yaml
samples: 50
parameters:
  - {name: loss_pct, random: {min: 0, max: 5}, set: ["network.link.loss_pct={}"]}
)";
  const std::vector<SweepPoint> a = SweepPoints(LoadSweep(WriteSweep("r1.yaml", text)));
  const std::vector<SweepPoint> b = SweepPoints(LoadSweep(WriteSweep("r2.yaml", text)));
  const std::vector<SweepPoint> c =
      SweepPoints(LoadSweep(WriteSweep("r3.yaml", text + "random_seed: 2\n")));
  ASSERT_EQ(a.size(), 50u);
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_GE(a[i].values[0], 0.0);
    EXPECT_LT(a[i].values[0], 5.0);
    EXPECT_EQ(a[i].key, b[i].key);
    sum += a[i].values[0];
  }
  EXPECT_NE(a[0].key, c[0].key);
  EXPECT_NEAR(sum / 50.0, 2.5, 0.7);  // the mean of 50 uniform draws: sd 0.2
}

// Choices: each value with --set values of its own (e.g. 3, 4 or 5 sensors).
TEST(SweepTest, ChoicesCarryTheirOwnSets) {
  const SweepSpec spec = LoadSweep(WriteSweep("choices.yaml", R"(base: base.yaml
parameters:
  - name: sensors
    choices:
      - {value: 3}
      - {value: 4, set: ["rig.sensors[3]={name: k4}"]}
  - {name: x, values: [1, 2]}
)"));
  const std::vector<SweepPoint> points = SweepPoints(spec);
  ASSERT_EQ(points.size(), 4u);
  EXPECT_EQ(points[0].sets, (std::vector<std::string>{"x=1"}));
  EXPECT_EQ(points[3].sets, (std::vector<std::string>{"rig.sensors[3]={name: k4}", "x=2"}));
}

// A wrong sweep file names the file, the line and the key.
TEST(SweepTest, BadSweepFilesNameTheProblem) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"parameters: [{name: a, values: [1]}]\n", "needs its base scenario"},
      {"base: nowhere.yaml\nparameters: [{name: a, values: [1]}]\n", "no scenario file"},
      {"base: base.yaml\n", "expected a list of parameters"},
      {"base: base.yaml\nparameters: [{name: a}]\n", "give exactly one of values, grid, random"},
      {"base: base.yaml\nparameters: [{name: a, values: [1], grid: {from: 0, to: 1}}]\n",
       "give exactly one of"},
      {"base: base.yaml\nparameters: [{name: a, values: [1], set: [\"a=1\"]}]\n",
       "is not PATH=VALUE with {}"},
      {"base: base.yaml\nparameters: [{name: a, values: [1]}]\nmode: replay\n", "mode"},
      {"base: base.yaml\nparameters: [{name: a, values: [1]}]\nmetrix: [x]\n", "metrix"},
  };
  for (const auto& [text, expected] : cases) {
    try {
      static_cast<void>(LoadSweep(WriteSweep("bad.yaml", text)));
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos)
          << expected << " in " << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    }
  }
}

// The shipped studies load, and every point's --set values make a scenario the loader accepts
// (but smoke's tilt of -95 deg, which it refuses on purpose).
TEST(SweepTest, TheShippedStudiesGiveValidScenarios) {
  int files = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(TRIGAIT_SOURCE_DIR) + "/scenarios/sweeps")) {
    if (entry.path().extension() != ".yaml") continue;
    ++files;
    const SweepSpec spec = LoadSweep(entry.path().string());
    for (const SweepPoint& point : SweepPoints(spec)) {
      const bool refused_on_purpose =
          entry.path().filename() == "smoke.yaml" && point.values.back() < -90.0;
      try {
        static_cast<void>(LoadScenario(spec.base_path, point.sets));
        EXPECT_FALSE(refused_on_purpose) << entry.path() << " point " << point.id;
      } catch (const ScenarioError& e) {
        EXPECT_TRUE(refused_on_purpose)
            << entry.path() << " point " << point.id << ": " << e.what();
      }
    }
  }
  EXPECT_GE(files, 5);
}

}  // namespace
}  // namespace trigait::harness
