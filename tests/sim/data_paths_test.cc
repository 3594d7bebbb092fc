#include "sim/data_paths.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

namespace trigait::sim {
namespace {

TEST(DataPathsTest, DefaultIsTheSourceTreeDataFolderWhichHasTheClip) {
  unsetenv("TRIGAIT_DATA_DIR");
  EXPECT_EQ(DataDir(), TRIGAIT_SOURCE_DATA_DIR);
  EXPECT_TRUE(std::filesystem::exists(DataPath("motion/cmu/07_04.bvh")));
}

TEST(DataPathsTest, EnvironmentOverridesAndAbsolutePathsStay) {
  setenv("TRIGAIT_DATA_DIR", "/opt/trigait-data", 1);
  EXPECT_EQ(DataDir(), "/opt/trigait-data");
  EXPECT_EQ(DataPath("motion/a.bvh"), "/opt/trigait-data/motion/a.bvh");
  EXPECT_EQ(DataPath("/abs/b.bvh"), "/abs/b.bvh");
  setenv("TRIGAIT_DATA_DIR", "", 1);  // empty counts as unset
  EXPECT_EQ(DataDir(), TRIGAIT_SOURCE_DATA_DIR);
  unsetenv("TRIGAIT_DATA_DIR");
}

}  // namespace
}  // namespace trigait::sim
