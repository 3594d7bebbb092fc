#pragma once
// `--set PATH=VALUE`: one scenario value changed for one invocation, applied to the parsed YAML
// tree before the strict reader runs, so that it passes exactly the file's validation.
#include <yaml-cpp/yaml.h>

#include <string>

namespace trigait::harness {

/// Applies one "path=value" override to the YAML tree: map keys by name (added when missing),
/// list entries by [index] (which must exist, or be one past the end: appended). The value is
/// parsed as YAML. Errors are
/// ScenarioErrors naming the override (key "--set PATH=VALUE") and `file`.
void ApplyOverride(YAML::Node& root, const std::string& assignment, const std::string& file);

}  // namespace trigait::harness
