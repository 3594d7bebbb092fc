#pragma once
// Strict reading of a YAML mapping for the scenario loader: every key must be read exactly once
// (what is left is an unknown key: a typo must not silently fall back to a default), values must
// have the right type, and what is wrong is a ScenarioError naming the file, the line and the
// dotted key path ("rig.sensors[0].pitch_deg").
#include <yaml-cpp/yaml.h>

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/config_check.h"
#include "core/vec3.h"
#include "harness/scenario.h"

namespace trigait::harness {

/// One YAML mapping being read.
class YamlMap {
 public:
  /// `path` is the mapping's dotted key path ("" at the top), `file` the name used in messages.
  /// Fails if `node` is not a mapping or has a key twice.
  YamlMap(const YAML::Node& node, std::string path, const std::string& file);

  /// The 1-based line of `node` in the file.
  int Line(const YAML::Node& node) const { return node.Mark().line + 1; }
  [[noreturn]] void Fail(const std::string& key_path, const YAML::Node& node,
                         const std::string& message) const;
  /// This mapping's path joined with `key`.
  std::string KeyPath(const std::string& key) const;

  /// The node at `key` (marked as read), or an invalid node if absent.
  YAML::Node Take(const std::string& key);
  bool Has(const std::string& key) const { return static_cast<bool>(node_[key]); }

  /// Reads a scalar of type T into `out` if the key is present (a wrong type fails).
  template <class T>
  void Read(const std::string& key, T& out);
  /// Reads a number that no component validates (the run's length, a check's bounds, a
  /// mounting error) and checks it lies in [low, high].
  void ReadNumber(const std::string& key, double& out, double low, double high);
  /// Reads [x, y, z] (three numbers) into `out` if present.
  void ReadVec3(const std::string& key, core::Vec3& out);
  /// Reads one of `choices` and returns its index, or -1 if absent.
  int ReadChoice(const std::string& key, const std::vector<std::string>& choices);
  /// A nested mapping, or nullopt if absent.
  std::optional<YamlMap> Child(const std::string& key);
  /// Every key not read is an error.
  void RejectUnknown() const;

  /// Fails at the first of a component's `problems` (core/config_check.h), whose fields are
  /// keys of this mapping (dotted: keys of its nested mappings), at the line of the key if the
  /// file gives it and of this mapping if not. `key_of_field` names the key of a field whose
  /// struct name differs from its key in the file.
  void Check(const core::ConfigProblems& problems,
             const std::map<std::string, std::string>& key_of_field = {}) const;

  const YAML::Node& node() const { return node_; }
  const std::string& file() const { return file_; }

 private:
  template <class T>
  static const char* TypeName();

  YAML::Node node_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> taken_;
};

template <class T>
const char* YamlMap::TypeName() {
  if constexpr (std::is_same_v<T, bool>) return "true or false";
  if constexpr (std::is_integral_v<T>) return "an integer";
  if constexpr (std::is_floating_point_v<T>) return "a number";
  return "a string";
}

template <class T>
void YamlMap::Read(const std::string& key, T& out) {
  const YAML::Node value = Take(key);
  if (!value) return;
  if (!value.IsScalar()) Fail(KeyPath(key), value, "expected a single value");
  try {
    out = value.as<T>();
  } catch (const YAML::Exception&) {
    Fail(KeyPath(key), value,
         std::string("expected ") + TypeName<T>() + ", got '" + value.Scalar() + "'");
  }
}

}  // namespace trigait::harness
