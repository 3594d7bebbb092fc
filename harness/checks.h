#pragma once
// A scenario's checks and reference figures against a run's results.json: metric paths
// ("accuracy.trilateration.rmse_mm", "fused.min"), their evaluation, and the schema test that
// finds a metric no run of the scenario can have.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "harness/scenario.h"

namespace trigait::harness {

/// One evaluated check.
struct CheckOutcome {
  Check check;
  bool found = false;  ///< false: the run did not measure the metric (the check fails)
  double value = 0.0;
  bool pass = false;
};

/// Looks `metric` up in `results` ("a.b.c"; a number indexes a list, "std_mm.0" is x; a last
/// part "min" or "max" over an object of numbers gives its smallest or largest member, e.g.
/// "fused.min"). False if absent.
bool LookUpMetric(const nlohmann::json& results, const std::string& metric, double& value);

/// Evaluates every check against `results` and appends them as results["checks"]. A value
/// exactly at a bound passes (min <= value <= max).
std::vector<CheckOutcome> EvaluateChecks(const std::vector<Check>& checks, nlohmann::json& results);

/// Adds results["reference"]: for each figure the figure and the measured value (null when
/// the run did not measure the metric).
void AddReference(const std::vector<ReferenceFigure>& reference, nlohmann::json& results);

/// Why no run of the scenario can have `metric` (its schema is `schema`, from ResultsSchema),
/// naming the closest metric it can have; "" when `metric` is one it can have.
std::string UnknownMetricProblem(const nlohmann::json& schema, const std::string& metric);

}  // namespace trigait::harness
