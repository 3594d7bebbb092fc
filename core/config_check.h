#pragma once
// Validation of plain configuration structs. Each component states the values it can use in one
// place, its configuration's Problems(); its constructor enforces them (ThrowIfInvalid) and the
// scenario loader asks the same function, so a value `trigait check` accepts is one the run
// accepts, and a value the run refuses is refused at load with the file's line.
#include <string>
#include <string_view>
#include <vector>

namespace trigait::core {

/// One value of a configuration that its component cannot use.
struct ConfigProblem {
  /// The field's name as in the struct and in scenario files, dotted for nested configurations
  /// ("window_size", "sync.window_size").
  std::string field;
  /// What is wrong, with the value: "must be an integer between 4 and 4096, got 3".
  std::string message;
};

using ConfigProblems = std::vector<ConfigProblem>;

/// Collects the problems of one configuration, in the project's wording.
class ConfigCheck {
 public:
  /// `value` must be finite and within [low, high]: "must be between L and H, got V".
  /// (Field names and messages are views: a check that passes allocates nothing, as components
  /// check their inputs on every call.)
  ConfigCheck& Range(std::string_view field, double value, double low, double high);
  /// `value` must be within [low, high]: "must be an integer between L and H, got V".
  ConfigCheck& IntRange(std::string_view field, long long value, long long low, long long high);
  /// Adds `message` for `field` unless `ok`.
  ConfigCheck& Require(bool ok, std::string_view field, std::string_view message);
  /// Adds the problems of a nested configuration, each field prefixed with "prefix.".
  ConfigCheck& Nested(std::string_view prefix, const ConfigProblems& nested);

  const ConfigProblems& problems() const { return problems_; }

 private:
  ConfigProblems problems_;
};

/// Throws std::invalid_argument("<component>: '<field>' <message>") for the first problem;
/// returns if there is none.
void ThrowIfInvalid(std::string_view component, const ConfigProblems& problems);

/// A number as messages print it: up to 10 significant digits, no trailing zeros ("0.3",
/// "3600", "1e+06").
std::string FormatNumber(double value);

}  // namespace trigait::core
