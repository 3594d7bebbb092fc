#include "harness/yaml_map.h"

#include <cmath>
#include <sstream>

namespace trigait::harness {

YamlMap::YamlMap(const YAML::Node& node, std::string path, const std::string& file)
    : node_(node), path_(std::move(path)), file_(file) {
  if (!node_.IsMap()) Fail(path_, node_, "expected a mapping of keys");
  // A key given twice is an error (YAML forbids it; the parser would keep one silently).
  std::set<std::string> seen;
  for (const auto& entry : node_) {
    if (!seen.insert(entry.first.Scalar()).second) {
      Fail(KeyPath(entry.first.Scalar()), entry.first, "given twice");
    }
  }
}

void YamlMap::Fail(const std::string& key_path, const YAML::Node& node,
                   const std::string& message) const {
  throw ScenarioError(file_, Line(node), key_path, message);
}

std::string YamlMap::KeyPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

YAML::Node YamlMap::Take(const std::string& key) {
  taken_.insert(key);
  return node_[key];
}

void YamlMap::ReadNumber(const std::string& key, double& out, double low, double high) {
  Read(key, out);
  const YAML::Node value = node_[key];
  if (value && (!std::isfinite(out) || out < low || out > high)) {
    Fail(KeyPath(key), value,
         "must be between " + core::FormatNumber(low) + " and " + core::FormatNumber(high) +
             ", got " + value.Scalar());
  }
}

void YamlMap::ReadVec3(const std::string& key, core::Vec3& out) {
  const YAML::Node value = Take(key);
  if (!value) return;
  if (!value.IsSequence() || value.size() != 3) {
    Fail(KeyPath(key), value, "expected a list of three numbers [x, y, z]");
  }
  double xyz[3];
  for (std::size_t i = 0; i < 3; ++i) {
    try {
      xyz[i] = value[i].as<double>();
    } catch (const YAML::Exception&) {
      Fail(KeyPath(key), value[i], "expected a number, got '" + value[i].Scalar() + "'");
    }
  }
  out = {xyz[0], xyz[1], xyz[2]};
}

int YamlMap::ReadChoice(const std::string& key, const std::vector<std::string>& choices) {
  std::string text;
  const YAML::Node value = node_[key];
  Read(key, text);
  if (!value) return -1;
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (choices[i] == text) return static_cast<int>(i);
  }
  std::string allowed;
  for (const std::string& choice : choices) allowed += (allowed.empty() ? "" : ", ") + choice;
  Fail(KeyPath(key), value, "must be one of: " + allowed + "; got '" + text + "'");
}

std::optional<YamlMap> YamlMap::Child(const std::string& key) {
  const YAML::Node value = Take(key);
  if (!value) return std::nullopt;
  return YamlMap(value, KeyPath(key), file_);
}

void YamlMap::RejectUnknown() const {
  for (const auto& entry : node_) {
    const std::string key = entry.first.Scalar();
    if (!taken_.count(key)) {
      Fail(KeyPath(key), entry.first, "unknown key (see scenarios/README.md for the keys)");
    }
  }
}

void YamlMap::Check(const core::ConfigProblems& problems,
                    const std::map<std::string, std::string>& key_of_field) const {
  if (problems.empty()) return;
  const core::ConfigProblem& problem = problems.front();
  const auto renamed = key_of_field.find(problem.field);
  const std::string key = renamed == key_of_field.end() ? problem.field : renamed->second;
  // The deepest node of the dotted key the file gives: its line is where the value is.
  YAML::Node node = node_;
  std::stringstream parts(key);
  std::string part;
  while (std::getline(parts, part, '.')) {
    if (!node.IsMap() || !node[part]) break;
    const YAML::Node child = node[part];
    node.reset(child);
  }
  throw ScenarioError(file_, Line(node), KeyPath(key), problem.message);
}

}  // namespace trigait::harness
