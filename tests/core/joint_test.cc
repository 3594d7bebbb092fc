#include "core/joint.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace trigait::core {
namespace {

TEST(JointTest, NameRoundTripForEveryJoint) {
  std::set<std::string> names;
  for (int i = 0; i < kJointCount; ++i) {
    const auto joint = JointFromIndex(i);
    ASSERT_TRUE(joint.has_value());
    const std::string_view name = JointName(*joint);
    EXPECT_FALSE(name.empty());
    EXPECT_EQ(JointFromName(name), joint);
    names.emplace(name);
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(kJointCount));
  EXPECT_EQ(JointName(JointId::kKneeLeft), "knee_left");
  EXPECT_EQ(JointName(JointId::kTarget), "target");
}

TEST(JointTest, UnknownNamesAndIndices) {
  EXPECT_FALSE(JointFromName("").has_value());
  EXPECT_FALSE(JointFromName("Knee_Left").has_value());
  EXPECT_FALSE(JointFromName("elbow").has_value());
  EXPECT_FALSE(JointFromIndex(-1).has_value());
  EXPECT_FALSE(JointFromIndex(kJointCount).has_value());
}

TEST(JointTest, GaitJointsAreTheSixLegJoints) {
  std::set<JointId> gait(kGaitJoints.begin(), kGaitJoints.end());
  EXPECT_EQ(gait.size(), 6u);
  EXPECT_FALSE(gait.contains(JointId::kTarget));
  // "In output order": hips, knees, ankles, left before right (the results' column order).
  EXPECT_EQ(kGaitJoints, (std::array<JointId, 6>{JointId::kHipLeft, JointId::kHipRight,
                                                 JointId::kKneeLeft, JointId::kKneeRight,
                                                 JointId::kAnkleLeft, JointId::kAnkleRight}));
  // Wire values are the enumerators' (JointFromIndex is their inverse).
  for (int i = 0; i < kJointCount; ++i) {
    EXPECT_EQ(static_cast<int>(JointFromIndex(i).value()), i);
  }
  EXPECT_EQ(JointFromName("ankle_right"), JointId::kAnkleRight);
}

}  // namespace
}  // namespace trigait::core
