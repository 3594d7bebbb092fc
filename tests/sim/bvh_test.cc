#include "sim/bvh.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "clip_text.h"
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

// The names of the original CMU subjects' ASF skeletons, as one conversion of the clips has them.
const std::vector<std::pair<std::string, std::string>> kAsfNames = {
    {"Hips", "root"},           {"LHipJoint", "lhipjoint"},
    {"LeftUpLeg", "lfemur"},    {"LeftLeg", "ltibia"},
    {"LeftFoot", "lfoot"},      {"LeftToeBase", "ltoes"},
    {"RHipJoint", "rhipjoint"}, {"RightUpLeg", "rfemur"},
    {"RightLeg", "rtibia"},     {"RightFoot", "rfoot"},
    {"RightToeBase", "rtoes"},  {"LowerBack", "lowerback"},
    {"Spine", "upperback"},     {"Spine1", "thorax"},
    {"Neck", "lowerneck"},      {"Neck1", "upperneck"},
    {"Head", "head"},           {"LeftShoulder", "lclavicle"},
    {"LeftArm", "lhumerus"},    {"LeftForeArm", "lradius"},
    {"LeftHand", "lwrist"},     {"RightShoulder", "rclavicle"},
    {"RightArm", "rhumerus"},   {"RightForeArm", "rradius"},
    {"RightHand", "rwrist"}};

TEST(BvhTest, TheOtherNamingsOfTheCmuClipsReadAsTrigaitsNames) {
  const BvhClip original = LoadBvh(DataPath("motion/cmu/07_04.bvh"));
  BvhClip asf = ParseBvh(ClipRenamed(kAsfNames), "07_04_asf.bvh");
  ASSERT_EQ(asf.FindJoint("LeftUpLeg"), -1);
  EXPECT_EQ(NormalizeJointNames(asf), static_cast<int>(kAsfNames.size()));
  ASSERT_EQ(asf.joints.size(), original.joints.size());
  for (std::size_t i = 0; i < asf.joints.size(); ++i) {
    EXPECT_EQ(asf.joints[i].name, original.joints[i].name);
    EXPECT_EQ(asf.joints[i].offset, original.joints[i].offset);
  }
  EXPECT_EQ(asf.frames, original.frames);
  // The Daz/Poser-friendly names of the legs and hips.
  BvhClip daz = ParseBvh(ClipRenamed({{"Hips", "hip"},
                                      {"LeftUpLeg", "lThigh"},
                                      {"LeftLeg", "lShin"},
                                      {"LeftFoot", "lFoot"},
                                      {"RightUpLeg", "rThigh"},
                                      {"RightLeg", "rShin"},
                                      {"RightFoot", "rFoot"}}),
                         "07_04_daz.bvh");
  NormalizeJointNames(daz);
  for (const char* name :
       {"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot"}) {
    EXPECT_GE(daz.FindJoint(name), 0) << name;
  }
}

TEST(BvhTest, AJointMapNamesTheJointsOfAnyNaming) {
  BvhClip clip = ParseBvh(ClipRenamed({{"LeftUpLeg", "Oberschenkel_L"}, {"LeftToeBase", "Zeh_L"}}),
                          "07_04_de.bvh");
  EXPECT_EQ(NormalizeJointNames(clip, {{"LeftUpLeg", "Oberschenkel_L"}, {"LeftToeBase", "Zeh_L"}}),
            2);
  EXPECT_GE(clip.FindJoint("LeftUpLeg"), 0);
  // The toe's end site follows it.
  EXPECT_GE(clip.FindJoint("LeftToeBase_End"), 0);
  // A map naming a joint the clip lacks says which.
  BvhClip again = ParseBvh(ClipRenamed({}), "07_04.bvh");
  try {
    NormalizeJointNames(again, {{"LeftUpLeg", "Thigh_L"}});
    FAIL() << "accepted a joint the clip lacks";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'Thigh_L'"), std::string::npos) << e.what();
  }
  // Two joints cannot get one name.
  try {
    NormalizeJointNames(again, {{"LeftUpLeg", "LeftLeg"}});
    FAIL() << "two joints named LeftUpLeg";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("LeftUpLeg"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace trigait::sim
