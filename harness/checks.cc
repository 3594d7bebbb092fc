#include "harness/checks.h"

#include <algorithm>
#include <sstream>

namespace trigait::harness {

using nlohmann::json;

bool LookUpMetric(const json& results, const std::string& metric, double& value) {
  // Walk the dotted path.
  const json* node = &results;
  std::stringstream parts(metric);
  std::string part;
  std::vector<std::string> path;
  while (std::getline(parts, part, '.')) path.push_back(part);
  for (std::size_t i = 0; i < path.size(); ++i) {
    const std::string& key = path[i];
    const bool last = i + 1 == path.size();
    if (node->is_object() && node->contains(key)) {
      node = &(*node)[key];
      continue;
    }
    // An index into a list ("bias_mm.0" is the x component).
    if (node->is_array() && !key.empty() &&
        key.find_first_not_of("0123456789") == std::string::npos && key.size() < 6) {
      const std::size_t index = std::stoul(key);
      if (index >= node->size()) return false;
      node = &(*node)[index];
      continue;
    }
    // An aggregate over an object of numbers.
    if (last && node->is_object() && !node->empty() && (key == "min" || key == "max")) {
      bool first = true;
      for (const auto& [name, member] : node->items()) {
        if (!member.is_number()) return false;
        const double member_value = member.get<double>();
        if (first || (key == "min" ? member_value < value : member_value > value))
          value = member_value;
        first = false;
      }
      return true;
    }
    return false;
  }
  if (!node->is_number()) return false;
  value = node->get<double>();
  return true;
}

std::vector<CheckOutcome> EvaluateChecks(const std::vector<Check>& checks, json& results) {
  std::vector<CheckOutcome> outcomes;
  json list = json::array();
  for (const Check& check : checks) {
    CheckOutcome outcome;
    outcome.check = check;
    outcome.found = LookUpMetric(results, check.metric, outcome.value);
    outcome.pass = outcome.found && outcome.value >= check.min && outcome.value <= check.max;
    json entry = {{"name", check.name}, {"metric", check.metric}, {"pass", outcome.pass}};
    entry["value"] = outcome.found ? json(outcome.value) : json(nullptr);
    if (check.max < 1e300) entry["max"] = check.max;
    if (check.min > -1e300) entry["min"] = check.min;
    entry["limit"] = check.max < 1e300 ? check.max : check.min;
    list.push_back(entry);
    outcomes.push_back(outcome);
  }
  results["checks"] = list;
  return outcomes;
}

void AddReference(const std::vector<ReferenceFigure>& reference, json& results) {
  if (reference.empty()) return;
  json list = json::array();
  for (const ReferenceFigure& entry : reference) {
    double measured = 0.0;
    const bool found = LookUpMetric(results, entry.metric, measured);
    list.push_back({{"metric", entry.metric},
                    {"reference", entry.figure},
                    {"measured", found ? json(measured) : json(nullptr)}});
  }
  results["reference"] = list;
}

namespace {

// Every metric path of `node` below `prefix`: numbers, list members by index, and "min"/"max"
// of objects whose members are numbers (as LookUpMetric reads them).
void CollectMetricPaths(const json& node, const std::string& prefix,
                        std::vector<std::string>& paths) {
  const std::string dot = prefix.empty() ? "" : prefix + ".";
  if (node.is_number()) {
    paths.push_back(prefix);
  } else if (node.is_array()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      CollectMetricPaths(node[i], dot + std::to_string(i), paths);
  } else if (node.is_object()) {
    bool all_numbers = !node.empty();
    for (const auto& [key, member] : node.items()) {
      CollectMetricPaths(member, dot + key, paths);
      all_numbers = all_numbers && member.is_number();
    }
    if (all_numbers) {
      paths.push_back(dot + "min");
      paths.push_back(dot + "max");
    }
  }
}

// The edit distance of two strings (insertions, deletions, substitutions).
std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string UnknownMetricProblem(const json& schema, const std::string& metric) {
  double value = 0.0;
  if (LookUpMetric(schema, metric, value)) return "";
  // The closest metric the scenario can have, if it is close.
  std::vector<std::string> paths;
  CollectMetricPaths(schema, "", paths);
  const std::string* closest = nullptr;
  std::size_t closest_distance = 0;
  for (const std::string& path : paths) {
    const std::size_t distance = EditDistance(metric, path);
    if (closest == nullptr || distance < closest_distance) {
      closest = &path;
      closest_distance = distance;
    }
  }
  std::string problem = "unknown metric '" + metric + "': no run of this scenario has it";
  if (closest != nullptr && closest_distance <= std::max<std::size_t>(3, metric.size() / 4)) {
    problem += " (did you mean '" + *closest + "'?)";
  }
  return problem;
}

}  // namespace trigait::harness
