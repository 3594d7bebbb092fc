#include "core/config_check.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace trigait::core {

std::string FormatNumber(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.10g", value);
  return text;
}

ConfigCheck& ConfigCheck::Range(std::string_view field, double value, double low, double high) {
  if (!std::isfinite(value) || value < low || value > high) {
    problems_.push_back({std::string(field), "must be between " + FormatNumber(low) + " and " +
                                    FormatNumber(high) + ", got " + FormatNumber(value)});
  }
  return *this;
}

ConfigCheck& ConfigCheck::IntRange(std::string_view field, long long value, long long low,
                                   long long high) {
  if (value < low || value > high) {
    problems_.push_back({std::string(field), "must be an integer between " + std::to_string(low) + " and " +
                                    std::to_string(high) + ", got " + std::to_string(value)});
  }
  return *this;
}

ConfigCheck& ConfigCheck::Require(bool ok, std::string_view field, std::string_view message) {
  if (!ok) problems_.push_back({std::string(field), std::string(message)});
  return *this;
}

ConfigCheck& ConfigCheck::Nested(std::string_view prefix, const ConfigProblems& nested) {
  for (const ConfigProblem& problem : nested) {
    problems_.push_back({std::string(prefix) + "." + problem.field, problem.message});
  }
  return *this;
}

void ThrowIfInvalid(std::string_view component, const ConfigProblems& problems) {
  if (problems.empty()) return;
  throw std::invalid_argument(std::string(component) + ": '" + problems.front().field + "' " +
                              problems.front().message);
}

}  // namespace trigait::core
