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
}

}  // namespace
}  // namespace trigait::core
