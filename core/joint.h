#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace trigait::core {

/// The points the rig tracks: the six lower-limb joints of the paper, and `kTarget`, the centre
/// of a static calibration target (the paper's Table II board).
enum class JointId : std::uint8_t {
  kHipLeft = 0,
  kHipRight = 1,
  kKneeLeft = 2,
  kKneeRight = 3,
  kAnkleLeft = 4,
  kAnkleRight = 5,
  kTarget = 6,
};
inline constexpr int kJointCount = 7;

/// The six gait joints, in output order.
inline constexpr std::array<JointId, 6> kGaitJoints = {JointId::kHipLeft,   JointId::kHipRight,
                                                       JointId::kKneeLeft,  JointId::kKneeRight,
                                                       JointId::kAnkleLeft, JointId::kAnkleRight};

/// The name used in files and results: "hip_left", ..., "target".
std::string_view JointName(JointId joint);
/// The JointId named `name`, or nullopt.
std::optional<JointId> JointFromName(std::string_view name);
/// The JointId with wire value `value`, or nullopt if out of range.
std::optional<JointId> JointFromIndex(int value);

}  // namespace trigait::core
