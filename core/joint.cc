#include "core/joint.h"

namespace trigait::core {
namespace {
constexpr std::array<std::string_view, kJointCount> kNames = {
    "hip_left", "hip_right", "knee_left", "knee_right", "ankle_left", "ankle_right", "target"};
}  // namespace

std::string_view JointName(JointId joint) { return kNames[static_cast<std::size_t>(joint)]; }

std::optional<JointId> JointFromName(std::string_view name) {
  for (int i = 0; i < kJointCount; ++i) {
    if (kNames[static_cast<std::size_t>(i)] == name) return static_cast<JointId>(i);
  }
  return std::nullopt;
}

std::optional<JointId> JointFromIndex(int value) {
  if (value < 0 || value >= kJointCount) return std::nullopt;
  return static_cast<JointId>(value);
}

}  // namespace trigait::core
