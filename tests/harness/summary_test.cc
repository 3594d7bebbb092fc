#include "harness/summary.h"

#include <gtest/gtest.h>

#include <string>

namespace trigait::harness {
namespace {

// The smallest results.json the summary prints.
nlohmann::json MinimalResults() {
  return {{"fused", nlohmann::json::object()},
          {"timing",
           {{"frames", 0},
            {"within_1ms_pct", 0.0},
            {"designed_interval_ms", 60.0},
            {"max_error_ms", 0.0},
            {"per_sensor", nlohmann::json::object()},
            {"sync_error_ms", {{"p50", 0.0}, {"p99", 0.0}, {"max", 0.0}, {"samples", 3}}}}}};
}

TEST(SummaryTest, ReferenceFiguresStandNextToTheMeasuredOnes) {
  nlohmann::json results = MinimalResults();
  results["reference"] = nlohmann::json::array(
      {{{"metric", "accuracy.trilateration.rmse_mm"}, {"reference", 12.2}, {"measured", 14.5}},
       {{"metric", "accuracy.single_k9.rmse_mm"}, {"reference", 18.0}, {"measured", nullptr}}});
  const std::string summary = SummaryTable(results, {});
  EXPECT_NE(summary.find("accuracy.trilateration.rmse_mm                               14.5"
                         "       12.2"),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("accuracy.single_k9.rmse_mm                                      -"
                         "         18"),
            std::string::npos)
      << summary;
}

// Each check is marked pass or FAIL by name, so a failing run says which check failed.
TEST(SummaryTest, ChecksAreMarkedPassOrFailByName) {
  Check fused{"fused positions per joint", "fused.min", 1000.0, 1e300, 1};
  Check sync{"sync error p99", "timing.sync_error_ms.p99", -1e300, 0.5, 2};
  Check missing{"unmeasured", "accuracy.trilateration.rmse_mm", -1e300, 1.0, 3};
  const std::vector<CheckOutcome> outcomes = {
      {fused, true, 998.0, false}, {sync, true, 0.148, true}, {missing, false, 0.0, false}};
  const std::string summary = SummaryTable(MinimalResults(), outcomes);
  EXPECT_NE(summary.find("  FAIL  fused positions per joint            998.0000  (>= 1000)"),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("  pass  sync error p99                         0.1480  (<= 0.5)"),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("  FAIL  unmeasured                           no value  (this run did "
                         "not measure accuracy.trilateration.rmse_mm)"),
            std::string::npos)
      << summary;
}

// Rows that could not be written are named with their file and reason.
TEST(SummaryTest, LostRowsAreNamed) {
  nlohmann::json results = MinimalResults();
  EXPECT_EQ(SummaryTable(results, {}).find("LOST ROWS"), std::string::npos);
  results["lost_rows"] = 7;
  results["files"] = {{"trajectories", {{"rows", 10}, {"lost", 7}, {"error", "disk full"}}},
                      {"timing", {{"rows", 3}, {"lost", 0}}}};
  const std::string summary = SummaryTable(results, {});
  EXPECT_NE(summary.find("LOST ROWS: 7 rows are missing from the files: trajectories 7 (disk "
                         "full)\n"),
            std::string::npos)
      << summary;
}

// A live server has no sync samples: the summary says so instead of printing zeros.
TEST(SummaryTest, UnmeasuredSyncSaysSo) {
  nlohmann::json results = MinimalResults();
  EXPECT_NE(SummaryTable(results, {}).find("sync error |synced - server| ms: p50 0.0000"),
            std::string::npos);
  results["timing"]["sync_error_ms"]["samples"] = 0;
  EXPECT_NE(SummaryTable(results, {}).find("sync error: not measured"), std::string::npos);
}

}  // namespace
}  // namespace trigait::harness
