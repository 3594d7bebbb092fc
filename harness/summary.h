#pragma once
// The human summary of a run, printed by `trigait run` and `trigait server`: RMSE per method
// and joint, fused counts, timing next to the paper's, sync, rejections, reference figures,
// lost rows and the checks.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "harness/checks.h"

namespace trigait::harness {

/// The summary of `results` (results.json) and its evaluated `checks`.
std::string SummaryTable(const nlohmann::json& results, const std::vector<CheckOutcome>& checks);

}  // namespace trigait::harness
