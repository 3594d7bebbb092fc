#include "harness/scenario_override.h"

#include <vector>

#include "harness/scenario.h"

namespace trigait::harness {
namespace {

// A copy of `node` without source marks, so that messages about it carry no line of the file.
YAML::Node WithoutMarks(const YAML::Node& node) {
  if (node.IsScalar()) return YAML::Node(node.Scalar());
  if (node.IsSequence()) {
    YAML::Node copy(YAML::NodeType::Sequence);
    for (const YAML::Node& item : node) copy.push_back(WithoutMarks(item));
    return copy;
  }
  if (node.IsMap()) {
    YAML::Node copy(YAML::NodeType::Map);
    for (const auto& entry : node) copy[entry.first.Scalar()] = WithoutMarks(entry.second);
    return copy;
  }
  return YAML::Node(YAML::NodeType::Null);
}

}  // namespace

void ApplyOverride(YAML::Node& root, const std::string& assignment, const std::string& file) {
  const auto fail = [&](const std::string& message) {
    throw ScenarioError(file, 0, "--set " + assignment, message);
  };
  const std::size_t equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0) fail("expected PATH=VALUE");
  const std::string path = assignment.substr(0, equals);
  YAML::Node value;
  try {
    value = WithoutMarks(YAML::Load(assignment.substr(equals + 1)));
  } catch (const YAML::ParserException& e) {
    fail("the value is not valid YAML: " + e.msg);
  }
  // The path's steps: "a.b[2].c" -> a, b, [2], c.
  struct Step {
    std::string key;
    long index = -1;  // >= 0: a list entry
  };
  std::vector<Step> steps;
  std::size_t at = 0;
  while (at < path.size()) {
    if (path[at] == '.') {
      if (at == 0 || at + 1 == path.size() || path[at + 1] == '.') fail("empty step in the path");
      ++at;
      continue;
    }
    if (path[at] == '[') {
      const std::size_t close = path.find(']', at);
      const std::string digits =
          path.substr(at + 1, close == std::string::npos ? 0 : close - at - 1);
      if (close == std::string::npos || digits.empty() ||
          digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 6) {
        fail("expected [N] with a list index N");
      }
      steps.push_back({"", std::stol(digits)});
      at = close + 1;
      continue;
    }
    const std::size_t end = path.find_first_of(".[", at);
    steps.push_back({path.substr(at, end == std::string::npos ? std::string::npos : end - at)});
    at = end == std::string::npos ? path.size() : end;
  }
  if (steps.empty() || steps.front().index >= 0) fail("the path must start with a key");
  // Walk to the parent of the last step (Node::reset rebinds; assignment would overwrite).
  YAML::Node node;
  node.reset(root);
  std::string walked;
  for (std::size_t i = 0; i + 1 < steps.size(); ++i) {
    const Step& step = steps[i];
    // (Appended piece by piece: GCC 12 warns falsely of -Wrestrict on a chain of +.)
    if (step.index >= 0) {
      walked.append("[").append(std::to_string(step.index)).append("]");
    } else {
      if (!walked.empty()) walked.append(".");
      walked.append(step.key);
    }
    if (step.index >= 0) {
      if (!node.IsSequence() || static_cast<std::size_t>(step.index) >= node.size()) {
        fail("'" + walked + "': no such list entry");
      }
      YAML::Node child = node[static_cast<std::size_t>(step.index)];
      node.reset(child);
    } else {
      if (!node.IsMap() && !node.IsNull()) fail("'" + walked + "' is not a mapping");
      if (!node[step.key]) node[step.key] = YAML::Node(YAML::NodeType::Map);
      YAML::Node child = node[step.key];
      node.reset(child);
    }
  }
  const Step& last = steps.back();
  if (last.index >= 0) {
    // An existing entry is replaced; the index one past the end appends (a sensor added).
    if (!node.IsSequence() || static_cast<std::size_t>(last.index) > node.size()) {
      std::string message = "no such list entry";
      if (node.IsSequence()) {
        const std::string size = std::to_string(node.size());
        message.append(" (the list has ").append(size).append(" entries: [").append(size);
        message.append("] appends one)");
      }
      fail(message);
    }
    if (static_cast<std::size_t>(last.index) == node.size()) {
      node.push_back(value);
    } else {
      node[static_cast<std::size_t>(last.index)] = value;
    }
  } else {
    if (!node.IsMap() && !node.IsNull()) fail("'" + walked + "' is not a mapping");
    node[last.key] = value;
  }
}

}  // namespace trigait::harness
