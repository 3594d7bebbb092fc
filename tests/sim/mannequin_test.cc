#include "sim/mannequin.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "sim/data_paths.h"

namespace trigait::sim {
namespace {

double Length(const std::array<double, 3>& v) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

const BvhClip& Clip() {
  static const BvhClip clip = LoadBvh(DataPath("motion/cmu/07_04.bvh"));
  return clip;
}

// Winter's proportions: thigh 0.245 H, shank 0.246 H, upper arm 0.186 H, forearm 0.146 H; the
// bone directions stay the clip's.
TEST(MannequinTest, SegmentLengthsFromHeight) {
  for (double H : {1.60, 1.76, 1.95}) {
    const Mannequin m(Clip(), H);
    for (const char* side : {"Left", "Right"}) {
      const std::string s = side;
      EXPECT_NEAR(Length(m.offset_m(Clip().FindJoint(s + "Leg"))), 0.245 * H, 1e-12);
      EXPECT_NEAR(Length(m.offset_m(Clip().FindJoint(s + "Foot"))), 0.246 * H, 1e-12);
      EXPECT_NEAR(Length(m.offset_m(Clip().FindJoint(s + "ForeArm"))), 0.186 * H, 1e-12);
      EXPECT_NEAR(Length(m.offset_m(Clip().FindJoint(s + "Hand"))), 0.146 * H, 1e-12);
    }
    // Direction kept: the scaled knee offset is parallel to the clip's.
    const int knee = Clip().FindJoint("LeftLeg");
    const auto& a = m.offset_m(knee);
    const auto& b = Clip().joints[static_cast<std::size_t>(knee)].offset;
    EXPECT_NEAR((a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (Length(a) * Length(b)), 1.0, 1e-12);
    // The implied clip height is plausible (CMU subject 07: ~1.65 m at 0.05644 m per unit).
    EXPECT_NEAR(H / m.body_scale_m_per_unit() * 0.05644, 1.65, 0.1);
  }
}

TEST(MannequinTest, MjcfHasTheBodyTreeAndPlausibleRadii) {
  const Mannequin m(Clip(), 1.76);
  const std::string& xml = m.Mjcf();
  for (const char* body : {"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightToeBase", "Spine1",
                           "Head", "LeftArm", "RightForeArm", "LeftHand"}) {
    EXPECT_NE(xml.find(std::string("<body name=\"") + body + "\""), std::string::npos) << body;
  }
  EXPECT_NE(xml.find("type=\"free\""), std::string::npos);
  EXPECT_NE(xml.find("type=\"plane\""), std::string::npos);
  // Thigh radius 0.0425 H = 0.0748 m, shank 0.029 H = 0.051 m.
  EXPECT_NE(xml.find("LeftUpLeg_thigh0\" type=\"capsule\""), std::string::npos);
  const auto thigh = xml.find("LeftUpLeg_thigh0");
  const auto size = xml.find("size=\"", thigh);
  const double radius = std::stod(xml.substr(size + 6));
  EXPECT_NEAR(radius, 0.0748, 0.001);
  EXPECT_EQ(m.foot_geom_names().size(), 4u);  // two feet, two toes
}

TEST(MannequinTest, RejectsBadInput) {
  EXPECT_THROW(Mannequin(Clip(), 0.5), std::invalid_argument);
  EXPECT_THROW(Mannequin(Clip(), std::nan("")), std::invalid_argument);
  BvhClip no_legs = Clip();
  no_legs.joints[static_cast<std::size_t>(no_legs.FindJoint("LeftLeg"))].name = "Knee";
  EXPECT_THROW(Mannequin(no_legs, 1.76), std::runtime_error);
}

}  // namespace
}  // namespace trigait::sim
