#pragma once
// results.json, the contract CI users script against (docs/results.md): built from a run's
// output (its accumulated figures and counters), and the schema of every metric a run of a
// scenario can have.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "harness/scenario.h"
#include "harness/simulation_run.h"

namespace trigait::harness {

/// Builds results.json (without "checks" and "reference", which checks.h adds).
nlohmann::json BuildResults(const RunOutput& output);

/// Every metric a run of `scenario` can have: results.json's shape for its sensors, methods,
/// joints and failure reasons, with every number present. Built by BuildResults from a
/// synthetic output holding one of everything, so it cannot drift from real results.
nlohmann::json ResultsSchema(const Scenario& scenario);

/// The methods a run of `scenario` makes estimates with, as results.json and the rows name them:
/// trilateration, least_squares, multiview, filtered, then single_<sensor> and tracker_<sensor>.
std::vector<std::string> MethodNames(const Scenario& scenario);

/// `value` rounded to `decimals` decimals for output (files stay readable and free of noise
/// digits); 0 for a value that is not finite (no NaN is ever written).
double RoundForOutput(double value, int decimals);

/// Writes `text` to `path` atomically (temporary file, then rename). Throws std::runtime_error
/// naming the path on failure.
void WriteFileAtomically(const std::string& path, const std::string& text);

}  // namespace trigait::harness
