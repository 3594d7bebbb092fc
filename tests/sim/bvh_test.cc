#include "sim/bvh.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "sim/data_paths.h"

namespace trigait::sim {
namespace {

const char* kSmall =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    "  JOINT Leg\n"
    "  {\n"
    "    OFFSET 1 -2 0\n"
    "    CHANNELS 3 Zrotation Yrotation Xrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 -3 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 4\n"
    "Frame Time: 0.01\n"
    "0 1 2 0 0 0 10 0 0\n"
    "0 1 2 0 0 0 11 0 0\n"
    "0 1 2 0 0 0 90 0 0\n"
    "0 1 2 0 0 0 13 0 0\n";

std::string ErrorOf(const std::string& text) {
  try {
    ParseBvh(text, "test.bvh");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(BvhTest, ParsesHierarchyAndFrames) {
  const BvhClip clip = ParseBvh(kSmall, "small");
  ASSERT_EQ(clip.joints.size(), 3u);
  EXPECT_EQ(clip.joints[1].name, "Leg");
  EXPECT_EQ(clip.joints[1].parent, 0);
  EXPECT_TRUE(clip.joints[2].end_site);
  EXPECT_EQ(clip.joints[2].name, "Leg_End");
  EXPECT_DOUBLE_EQ(clip.joints[2].offset[1], -3.0);
  EXPECT_EQ(clip.channel_count, 9);
  EXPECT_EQ(clip.joints[1].first_channel, 6);
  EXPECT_EQ(clip.joints[1].channels[0], BvhChannel::kZrotation);
  ASSERT_EQ(clip.frames.size(), 4u);
  EXPECT_DOUBLE_EQ(clip.frames[3][6], 13.0);
  EXPECT_DOUBLE_EQ(clip.frame_time_s, 0.01);
  EXPECT_EQ(clip.FindJoint("Leg"), 1);
  EXPECT_EQ(clip.FindJoint("Arm"), -1);
}

TEST(BvhTest, ErrorsNameTheLine) {
  std::string bad_number = kSmall;
  bad_number.replace(bad_number.find("OFFSET 1 -2 0"), 13, "OFFSET 1 x 0");
  EXPECT_NE(ErrorOf(bad_number).find("test.bvh line 8"), std::string::npos) << ErrorOf(bad_number);

  std::string short_frame = kSmall;
  short_frame.replace(short_frame.find("0 1 2 0 0 0 11 0 0"), 18, "0 1 2 0 0 0 11 0");
  EXPECT_NE(ErrorOf(short_frame).find("line 20: frame 1 has fewer"), std::string::npos)
      << ErrorOf(short_frame);

  std::string long_frame = kSmall;
  long_frame.replace(long_frame.find("0 1 2 0 0 0 11 0 0"), 18, "0 1 2 0 0 0 11 0 0 5");
  EXPECT_NE(ErrorOf(long_frame).find("more than 9 values"), std::string::npos)
      << ErrorOf(long_frame);

  std::string bad_channel = kSmall;
  bad_channel.replace(bad_channel.find("Zrotation Yrotation Xrotation\n    End"), 9, "Wrotation");
  EXPECT_NE(ErrorOf(bad_channel).find("line 9: unknown channel"), std::string::npos)
      << ErrorOf(bad_channel);

  std::string truncated = kSmall;
  truncated.resize(truncated.find("0 1 2 0 0 0 90"));
  EXPECT_NE(ErrorOf(truncated).find("after 2 of 4 frames"), std::string::npos)
      << ErrorOf(truncated);

  EXPECT_NE(ErrorOf("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0\n").find("end of file"),
            std::string::npos);
  EXPECT_NE(ErrorOf("").find("line 1"), std::string::npos);
}

TEST(BvhTest, MissingFileNamesThePath) {
  try {
    LoadBvh("/nonexistent/clip.bvh");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/clip.bvh"), std::string::npos);
  }
}

TEST(BvhTest, RemovesSingleFrameSpikesOnly) {
  BvhClip clip = ParseBvh(kSmall, "small");
  EXPECT_EQ(RemoveSingleFrameSpikes(clip, 30.0), 1);
  EXPECT_DOUBLE_EQ(clip.frames[2][6], 12.0);  // mean of 11 and 13
  EXPECT_DOUBLE_EQ(clip.frames[1][6], 11.0);
  // Wrap-around is not a spike: 179 -> -179 is a 2 degree step.
  BvhClip wrap = ParseBvh(kSmall, "small");
  wrap.frames[1][6] = 179.0;
  wrap.frames[2][6] = -179.0;
  wrap.frames[3][6] = -177.0;
  wrap.frames[0][6] = 177.0;
  EXPECT_EQ(RemoveSingleFrameSpikes(wrap, 30.0), 0);
}

TEST(BvhTest, LoadsTheCmuClips) {
  const BvhClip clip = LoadBvh(DataPath("motion/cmu/07_04.bvh"));
  EXPECT_EQ(clip.frames.size(), 450u);
  EXPECT_NEAR(clip.frame_time_s, 1.0 / 120.0, 1e-6);
  ASSERT_GE(clip.FindJoint("LeftFoot"), 0);
  EXPECT_EQ(clip.joints[static_cast<std::size_t>(clip.FindJoint("LeftFoot"))].parent,
            clip.FindJoint("LeftLeg"));
  const BvhClip other = LoadBvh(DataPath("motion/cmu/07_06.bvh"));
  EXPECT_EQ(other.frames.size(), 418u);
}

TEST(BvhTest, WrapDeg) {
  EXPECT_DOUBLE_EQ(WrapDeg(190.0), -170.0);
  EXPECT_DOUBLE_EQ(WrapDeg(-190.0), 170.0);
  EXPECT_DOUBLE_EQ(WrapDeg(180.0), 180.0);
  EXPECT_DOUBLE_EQ(WrapDeg(720.5), 0.5);
}

}  // namespace
}  // namespace trigait::sim
