#pragma once
// Turns a run's output into the files CI users script against: results.json (the contract in
// docs/results.md), trajectories.csv, timing.csv, and the printed summary.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "harness/scenario.h"
#include "harness/simulation_run.h"

namespace trigait::harness {

/// One evaluated check.
struct CheckOutcome {
  Check check;
  bool found = false;  ///< false: the run did not measure the metric (the check fails)
  double value = 0.0;
  bool pass = false;
};

/// Builds results.json (without "checks", which EvaluateChecks adds).
nlohmann::json BuildResults(const RunOutput& output);

/// Looks `metric` up in `results` ("a.b.c"; a number indexes a list, "std_mm.0" is x; a last
/// part "min" or "max" over an object of numbers gives its smallest or largest member, e.g.
/// "fused.min"). False if absent.
bool LookUpMetric(const nlohmann::json& results, const std::string& metric, double& value);

/// Evaluates every check against `results` and appends them as results["checks"].
std::vector<CheckOutcome> EvaluateChecks(const std::vector<Check>& checks, nlohmann::json& results);

/// Adds results["reference"]: for each figure the figure and the measured value (null when
/// the run did not measure the metric).
void AddReference(const std::vector<ReferenceFigure>& reference, nlohmann::json& results);

/// Every metric a run of `scenario` can have: results.json's shape for its sensors, methods,
/// joints and failure reasons, with every number present. Built by BuildResults from a
/// synthetic output holding one of everything, so it cannot drift from real results.
nlohmann::json ResultsSchema(const Scenario& scenario);

/// Why no run of the scenario can have `metric` (its schema is `schema`), naming the closest
/// metric it can have; "" when `metric` is one it can have.
std::string UnknownMetricProblem(const nlohmann::json& schema, const std::string& metric);

/// Writes `text` to `path` atomically (temporary file, then rename). Throws std::runtime_error
/// naming the path on failure.
void WriteFileAtomically(const std::string& path, const std::string& text);

/// trajectories.csv: one row per estimate with its ground truth (empty cells when unknown).
std::string TrajectoriesCsv(const RunOutput& output);
/// timing.csv: one row per measurement datagram the server accepted.
std::string TimingCsv(const RunOutput& output);

/// sync.csv: one row per sync-error sample (true time, sensor, synchronized minus server clock).
std::string SyncCsv(const RunOutput& output);

/// The human summary: RMSE per method and joint, timing, real-time factor, checks.
std::string SummaryTable(const nlohmann::json& results, const std::vector<CheckOutcome>& checks);

}  // namespace trigait::harness
