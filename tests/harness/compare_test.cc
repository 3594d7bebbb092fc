#include "harness/compare.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "harness/scenario.h"

namespace trigait::harness {
namespace {

// paper_walk's shipped baseline: a real results file (every section a run writes).
nlohmann::json PaperWalkBaseline() {
  return ReadResultsFile(std::string(TRIGAIT_SOURCE_DIR) + "/scenarios/baselines/paper_walk.json");
}

// The JSON pointer of a metric path ("accuracy.filtered.rmse_mm" -> /accuracy/filtered/rmse_mm).
nlohmann::json::json_pointer Pointer(const std::string& path) {
  std::string pointer = "/" + path;
  for (char& c : pointer) c = c == '.' ? '/' : c;
  return nlohmann::json::json_pointer(pointer);
}

// Every numeric leaf's path under `node`.
void NumericPaths(const nlohmann::json& node, const std::string& path,
                  std::vector<std::string>& paths) {
  if (node.is_object()) {
    for (const auto& [key, value] : node.items()) {
      NumericPaths(value, path.empty() ? key : path + "." + key, paths);
    }
  } else if (node.is_array()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      NumericPaths(node[i], path + "." + std::to_string(i), paths);
    }
  } else if (node.is_number()) {
    paths.push_back(path);
  }
}

const MetricComparison* Find(const Comparison& comparison, const std::string& path) {
  for (const MetricComparison& metric : comparison.metrics) {
    if (metric.path == path) return &metric;
  }
  return nullptr;
}

// The verdict on `path` by name ("absent": not compared).
std::string VerdictOf(const Comparison& comparison, const std::string& path) {
  const MetricComparison* metric = Find(comparison, path);
  return metric != nullptr ? VerdictName(metric->verdict) : "absent";
}

// A file in the test's temporary folder with `text`.
std::string TempFile(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("trigait_compare_test_" + name);
  std::ofstream(path) << text;
  return path.string();
}

TEST(MetricPathTest, StarsMatchWithinAPartAndDoubleStarsAnyNumberOfParts) {
  EXPECT_TRUE(MetricPathMatches("accuracy.*.rmse_mm", "accuracy.filtered.rmse_mm"));
  EXPECT_FALSE(MetricPathMatches("accuracy.*.rmse_mm", "accuracy.filtered.per_joint.hip.rmse_mm"));
  EXPECT_TRUE(MetricPathMatches("accuracy.**.rmse_mm", "accuracy.filtered.per_joint.hip.rmse_mm"));
  EXPECT_TRUE(MetricPathMatches("accuracy.**.rmse_mm", "accuracy.rmse_mm"));  // none between
  EXPECT_TRUE(MetricPathMatches("server.rejected_*", "server.rejected_stale"));
  EXPECT_FALSE(MetricPathMatches("server.rejected_*", "server.received"));
  EXPECT_TRUE(MetricPathMatches("**", "wall_s"));
  EXPECT_FALSE(MetricPathMatches("wall_s", "wall_s.x"));
  EXPECT_FALSE(MetricPathMatches("accuracy", "accuracy_extra"));
}

TEST(CompareTest, IdenticalFilesHaveNoDifference) {
  const nlohmann::json baseline = PaperWalkBaseline();
  const Comparison comparison = CompareResults(baseline, baseline, DefaultToleranceRules());
  EXPECT_FALSE(comparison.regressed());
  EXPECT_GT(comparison.metrics.size(), 500u);
  EXPECT_EQ(comparison.Count(Verdict::kIdentical), static_cast<int>(comparison.metrics.size()));
  EXPECT_TRUE(comparison.notes.empty());
  EXPECT_NE(ComparisonTable(comparison).find("no regression"), std::string::npos);
}

// Bound: every accuracy metric (rmse, std and bias per method and joint, and their counts) made
// 5 % worse is a regression of exactly that metric; 5 % better an improvement. Bias and std are
// written to 0.001 mm: a metric whose 5 % is below that cannot change visibly in a file and is
// skipped (none is in paper_walk's baseline; at most 1 % of them may be).
TEST(CompareTest, AFivePercentRegressionOfAnyAccuracyMetricIsNamed) {
  const nlohmann::json baseline = PaperWalkBaseline();
  std::vector<std::string> paths;
  NumericPaths(baseline["accuracy"], "accuracy", paths);
  ASSERT_GT(paths.size(), 400u);
  const auto rules = DefaultToleranceRules();
  int invisible = 0;
  for (const std::string& path : paths) {
    const double value = baseline[Pointer(path)].get<double>();
    if (std::abs(value) * 0.05 < 0.001) {
      ++invisible;
      continue;
    }
    const bool is_count = path.size() > 2 && path.substr(path.size() - 2) == ".n";
    for (const bool worse : {true, false}) {
      nlohmann::json changed = baseline;
      // Worse: an error 5 % larger in magnitude, 5 % fewer samples.
      const double factor = (worse != is_count) ? 1.05 : 0.95;
      changed[Pointer(path)] = is_count ? std::floor(value * factor) : value * factor;
      const Comparison comparison = CompareResults(baseline, changed, rules);
      const MetricComparison* metric = Find(comparison, path);
      ASSERT_NE(metric, nullptr) << path;
      EXPECT_EQ(metric->verdict, worse ? Verdict::kRegressed : Verdict::kImproved) << path;
      EXPECT_EQ(comparison.regressed(), worse) << path;
      EXPECT_EQ(comparison.Count(Verdict::kIdentical),
                static_cast<int>(comparison.metrics.size()) - 1)
          << path;
    }
  }
  EXPECT_LE(invisible, static_cast<int>(paths.size()) / 100);
}

TEST(CompareTest, ASmallChangeIsWithinTolerance) {
  const nlohmann::json baseline = PaperWalkBaseline();
  nlohmann::json changed = baseline;
  const double rmse = baseline["accuracy"]["filtered"]["rmse_mm"].get<double>();
  changed["accuracy"]["filtered"]["rmse_mm"] = rmse * 1.01;
  const Comparison comparison = CompareResults(baseline, changed, DefaultToleranceRules());
  const MetricComparison* metric = Find(comparison, "accuracy.filtered.rmse_mm");
  ASSERT_NE(metric, nullptr);
  EXPECT_EQ(metric->verdict, Verdict::kWithinTolerance);
  EXPECT_NEAR(metric->tolerance, 0.02 * rmse, 1e-9);
  EXPECT_NEAR(*metric->delta_pct(), 1.0, 1e-9);
  EXPECT_FALSE(comparison.regressed());
}

TEST(CompareTest, WallClockFieldsAreIgnored) {
  nlohmann::json baseline = PaperWalkBaseline();
  baseline["wall_s"] = 2.0;
  baseline["realtime_factor"] = 31.0;
  nlohmann::json slower = baseline;
  slower["wall_s"] = 20.0;
  slower["realtime_factor"] = 3.1;
  const Comparison comparison = CompareResults(baseline, slower, DefaultToleranceRules());
  EXPECT_EQ(Find(comparison, "wall_s"), nullptr);
  EXPECT_EQ(Find(comparison, "realtime_factor"), nullptr);
  EXPECT_EQ(comparison.Count(Verdict::kIdentical), static_cast<int>(comparison.metrics.size()));
  EXPECT_GT(comparison.ignored, 2);  // and the checks' and reference's copies of metrics
}

TEST(CompareTest, AMissingMetricRegressesANewOneDoesNot) {
  const nlohmann::json baseline = PaperWalkBaseline();
  nlohmann::json changed = baseline;
  changed["accuracy"].erase("multiview");
  changed["accuracy"]["newmethod"] = {{"rmse_mm", 12.0}};
  const Comparison comparison = CompareResults(baseline, changed, DefaultToleranceRules());
  const MetricComparison* missing = Find(comparison, "accuracy.multiview.rmse_mm");
  ASSERT_NE(missing, nullptr);
  EXPECT_EQ(missing->verdict, Verdict::kMissing);
  const MetricComparison* added = Find(comparison, "accuracy.newmethod.rmse_mm");
  ASSERT_NE(added, nullptr);
  EXPECT_EQ(added->verdict, Verdict::kNew);
  EXPECT_TRUE(comparison.regressed());
  const auto lines = RegressionLines(comparison);
  ASSERT_FALSE(lines.empty());
  EXPECT_NE(lines.front().find("is missing"), std::string::npos);
}

TEST(CompareTest, AFailureTallyAbsentFromAFileIsZeroThere) {
  nlohmann::json baseline = PaperWalkBaseline();
  baseline["fusion_failures"] = {{"multiview", {{"hip_left", {{"too_few_views", 5}}}}}};
  nlohmann::json none = baseline;
  none.erase("fusion_failures");
  none["fusion_failures"] = nlohmann::json::object();
  const Comparison better = CompareResults(baseline, none, DefaultToleranceRules());
  const MetricComparison* tally = Find(better, "fusion_failures.multiview.hip_left.too_few_views");
  ASSERT_NE(tally, nullptr);
  EXPECT_EQ(tally->verdict, Verdict::kImproved);
  EXPECT_EQ(*tally->result, 0.0);
  // The other way round: 0 to 5 failures (beyond the tolerance of 2) regresses.
  const Comparison worse = CompareResults(none, baseline, DefaultToleranceRules());
  EXPECT_EQ(VerdictOf(worse, "fusion_failures.multiview.hip_left.too_few_views"), "regressed");
}

TEST(CompareTest, AMetricWithoutDirectionChangesButNeverRegresses) {
  const nlohmann::json baseline = PaperWalkBaseline();
  nlohmann::json changed = baseline;
  changed["events_run"] = baseline["events_run"].get<double>() + 100.0;
  changed["trace_hash"] = "0000000000000000";
  const Comparison comparison = CompareResults(baseline, changed, DefaultToleranceRules());
  EXPECT_EQ(VerdictOf(comparison, "events_run"), "changed");
  EXPECT_EQ(VerdictOf(comparison, "trace_hash"), "changed");
  EXPECT_FALSE(comparison.regressed());
}

TEST(CompareTest, AnotherScenarioIsAnErrorAnotherSeedANote) {
  const nlohmann::json baseline = PaperWalkBaseline();
  nlohmann::json other = baseline;
  other["scenario"] = "ideal";
  try {
    static_cast<void>(CompareResults(baseline, other, DefaultToleranceRules()));
    FAIL() << "another scenario compared";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'paper_walk'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'ideal'"), std::string::npos) << e.what();
  }
  nlohmann::json reseeded = baseline;
  reseeded["seed"] = 7;
  const Comparison comparison = CompareResults(baseline, reseeded, DefaultToleranceRules());
  ASSERT_EQ(comparison.notes.size(), 1u);
  EXPECT_NE(comparison.notes.front().find("seeds differ"), std::string::npos);
}

TEST(CompareTest, AToleranceFileOverridesTheBuiltInRules) {
  const std::string path = TempFile("rules.yaml",
                                    "rules:\n"
                                    "  - metric: accuracy.filtered.**\n"
                                    "    better: lower\n"
                                    "    rel: 0.10\n"
                                    "  - metric: timing.**\n"
                                    "    ignore: true\n");
  const auto rules = LoadToleranceRules(path);
  const nlohmann::json baseline = PaperWalkBaseline();
  nlohmann::json changed = baseline;
  changed["accuracy"]["filtered"]["rmse_mm"] =
      baseline["accuracy"]["filtered"]["rmse_mm"].get<double>() * 1.05;
  changed["timing"]["max_error_ms"] = 1000.0;
  const Comparison comparison = CompareResults(baseline, changed, rules);
  const MetricComparison* rmse = Find(comparison, "accuracy.filtered.rmse_mm");
  ASSERT_NE(rmse, nullptr);
  EXPECT_EQ(rmse->verdict, Verdict::kWithinTolerance);
  EXPECT_NE(rmse->rule.find(path + ":2"), std::string::npos) << rmse->rule;
  EXPECT_EQ(Find(comparison, "timing.max_error_ms"), nullptr);
  EXPECT_FALSE(comparison.regressed());
  // Without the file: the same change regresses.
  EXPECT_TRUE(CompareResults(baseline, changed, DefaultToleranceRules()).regressed());
}

// A bad tolerances file names the file, the line and the key.
TEST(CompareTest, ABadToleranceFileNamesWhatIsWrongAndWhere) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"rules:\n  - metric: accuracy.**\n    better: smaller\n", ":3"},
      {"rules:\n  - metric: accuracy.**\n    rel: -1\n", "rules[0].rel"},
      {"rules:\n  - better: lower\n", "rules[0].metric"},
      {"rules:\n  - metric: a\n    tolerance: 3\n", "rules[0].tolerance"},
      {"rule:\n  - metric: a\n", "rules"},
      {"rules: [\n", "not valid YAML"},
      {"", "empty"},
  };
  for (const auto& [text, expected] : cases) {
    const std::string path = TempFile("bad.yaml", text);
    try {
      static_cast<void>(LoadToleranceRules(path));
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(static_cast<void>(LoadToleranceRules("/nonexistent/rules.yaml")), ScenarioError);
}

TEST(CompareTest, ABadResultsFileNamesItself) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{\"scenario\": \"x\", ", "not valid JSON (at byte"},
      {"[1, 2]", "not a trigait results file"},
      {"{\"accuracy\": {}}", "not a trigait results file"},
  };
  for (const auto& [text, expected] : cases) {
    const std::string path = TempFile("bad.json", text);
    try {
      static_cast<void>(ReadResultsFile(path));
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(static_cast<void>(ReadResultsFile("/nonexistent/results.json")),
               std::invalid_argument);
}

TEST(CompareTest, TheJsonHasEveryMetricAndTheCounts) {
  const nlohmann::json baseline = PaperWalkBaseline();
  nlohmann::json changed = baseline;
  changed["accuracy"]["filtered"]["rmse_mm"] =
      baseline["accuracy"]["filtered"]["rmse_mm"].get<double>() * 1.5;
  const Comparison comparison = CompareResults(baseline, changed, DefaultToleranceRules());
  const nlohmann::json json = ComparisonJson(comparison);
  EXPECT_TRUE(json["regressed"].get<bool>());
  EXPECT_EQ(json["counts"]["regressed"].get<int>(), 1);
  EXPECT_EQ(json["metrics"].size(), comparison.metrics.size());
  bool found = false;
  for (const nlohmann::json& metric : json["metrics"]) {
    if (metric["metric"] != "accuracy.filtered.rmse_mm") continue;
    found = true;
    EXPECT_EQ(metric["verdict"], "regressed");
    EXPECT_EQ(metric["better"], "lower");
    EXPECT_NEAR(metric["delta_pct"].get<double>(), 50.0, 1e-9);
  }
  EXPECT_TRUE(found);
  const std::string table = ComparisonTable(comparison);
  EXPECT_NE(table.find("accuracy.filtered.rmse_mm"), std::string::npos);
  EXPECT_NE(table.find("REGRESSION"), std::string::npos);
}

}  // namespace
}  // namespace trigait::harness
