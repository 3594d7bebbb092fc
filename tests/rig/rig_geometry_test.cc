#include "rig/rig_geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "tests/rig/rig_fakes.h"

namespace trigait::rig {
namespace {

std::string ErrorOf(const RigGeometry& g) {
  try {
    ValidateRigGeometry(g);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(RigGeometryTest, PaperLikeGeometryIsValid) {
  EXPECT_EQ(ErrorOf(testing::PaperLikeGeometry()), "");
}

TEST(RigGeometryTest, ImpossibleGeometriesAreRejectedNamingTheSensors) {
  RigGeometry g = testing::PaperLikeGeometry();
  g.sensors.pop_back();
  EXPECT_NE(ErrorOf(g).find("at least 3"), std::string::npos);

  g = testing::PaperLikeGeometry();
  g.sensors[1].p_WC_m.z += 0.002;  // 2 mm off the plane
  const std::string tilted = ErrorOf(g);
  EXPECT_NE(tilted.find("k1"), std::string::npos) << tilted;
  EXPECT_NE(tilted.find("k2"), std::string::npos) << tilted;
  EXPECT_NE(tilted.find("horizontal plane"), std::string::npos) << tilted;
  g.sensors[1].p_WC_m.z -= 0.0015;  // 0.5 mm: within the tolerance
  EXPECT_EQ(ErrorOf(g), "");

  g = testing::PaperLikeGeometry();
  g.sensors[2].p_WC_m = {6.0, 0.0, 1.0};  // on the line k1-k2
  const std::string collinear = ErrorOf(g);
  EXPECT_NE(collinear.find("collinear"), std::string::npos) << collinear;
  EXPECT_NE(collinear.find("k3"), std::string::npos) << collinear;

  g = testing::PaperLikeGeometry();
  g.sensors[2].p_WC_m = {1.5, 10.5, 1.0};  // 10.6 m from k1
  const std::string far = ErrorOf(g);
  EXPECT_NE(far.find("'k1' and 'k3'"), std::string::npos) << far;
  EXPECT_NE(far.find("10 m"), std::string::npos) << far;

  g = testing::PaperLikeGeometry();
  g.sensors[1].p_WC_m = g.sensors[0].p_WC_m;
  EXPECT_NE(ErrorOf(g).find("0 m apart"), std::string::npos) << ErrorOf(g);  // coincident

  g = testing::PaperLikeGeometry();
  g.sensors[0].p_WC_m.x = std::nan("");
  EXPECT_NE(ErrorOf(g).find("sensor 'k1': 'position_m' coordinates must be finite"),
            std::string::npos)
      << ErrorOf(g);
}

TEST(RigGeometryTest, PlaneFrameHasK1AtOriginK2OnXAndK3AtPositiveY) {
  RigGeometry g = testing::PaperLikeGeometry();
  const PlaneFrame f = MakePlaneFrame(g);
  const core::Vec3 k2 = f.ToFrame(g.sensors[1].p_WC_m);
  const core::Vec3 k3 = f.ToFrame(g.sensors[2].p_WC_m);
  EXPECT_NEAR(k2.x, 3.0, 1e-12);
  EXPECT_NEAR(k2.y, 0.0, 1e-12);
  EXPECT_NEAR(k3.x, 1.5, 1e-12);
  EXPECT_NEAR(k3.y, 4.6, 1e-12);
  EXPECT_NEAR(k3.z, 0.0, 1e-12);
  // Here T's z is world up, so points below the plane are on T's -z side.
  EXPECT_NEAR(f.z_W.z, 1.0, 1e-12);
  EXPECT_FALSE(PointsOnPositiveZ(g, f));
  // Round trip.
  const core::Vec3 p{0.3, -2.0, 7.0};
  const core::Vec3 back = f.ToWorld(f.ToFrame(p));
  EXPECT_NEAR((back - p).Norm(), 0.0, 1e-12);

  // Sensors listed clockwise seen from above: T's z points down, and the side flips.
  std::swap(g.sensors[0], g.sensors[1]);
  const PlaneFrame flipped = MakePlaneFrame(g);
  EXPECT_NEAR(flipped.z_W.z, -1.0, 1e-12);
  EXPECT_TRUE(PointsOnPositiveZ(g, flipped));
  EXPECT_NEAR(SensorDistance(g, 0, 1), 3.0, 1e-12);
}

TEST(RigGeometryTest, CameraFrameRoundTrip) {
  const RigGeometry g = testing::PaperLikeGeometry();
  for (const SensorPlacement& s : g.sensors) {
    const core::Vec3 p{1.2, 2.3, 0.4};
    EXPECT_NEAR((CameraToWorld(s, WorldToCamera(s, p)) - p).Norm(), 0.0, 1e-12);
    EXPECT_GT(WorldToCamera(s, p).z, 0.0) << s.name << " sees the walking area";
  }
}

// Tilted cameras: a rotation (orthonormal, right-handed), the optical axis pitched as asked,
// roll turning the image's right side down, and the level camera unchanged by zero tilt.
TEST(RigGeometryTest, PitchAndRollTiltTheCamera) {
  SensorPlacement level;
  level.yaw_deg = 90.0;  // looking along +y
  level.p_WC_m = {0.0, 0.0, 2.0};
  SensorPlacement tilted = level;
  tilted.pitch_deg = -20.0;
  double R[9];
  CameraRotation(tilted, R);
  const core::Vec3 x{R[0], R[3], R[6]}, y{R[1], R[4], R[7]}, z{R[2], R[5], R[8]};
  EXPECT_NEAR(x.Dot(y), 0.0, 1e-15);
  EXPECT_NEAR(y.Dot(z), 0.0, 1e-15);
  EXPECT_NEAR(x.Norm(), 1.0, 1e-15);
  EXPECT_NEAR((x.Cross(y) - z).Norm(), 0.0, 1e-15);  // right-handed
  // The optical axis looks 20 deg down: a point straight ahead of it is on the axis.
  EXPECT_NEAR(z.z, -std::sin(20.0 * std::numbers::pi / 180.0), 1e-15);
  const core::Vec3 on_axis = tilted.p_WC_m + 3.0 * z;
  const core::Vec3 p_C = WorldToCamera(tilted, on_axis);
  EXPECT_NEAR(p_C.x, 0.0, 1e-12);
  EXPECT_NEAR(p_C.y, 0.0, 1e-12);
  EXPECT_NEAR(p_C.z, 3.0, 1e-12);
  // The range |p_C| is the same for any tilt (the trilateration's input does not change).
  const core::Vec3 ankle{0.4, 3.0, 0.1};
  EXPECT_NEAR(WorldToCamera(tilted, ankle).Norm(), WorldToCamera(level, ankle).Norm(), 1e-12);
  // A point below the level axis is further down in the level image than in the tilted one.
  EXPECT_GT(WorldToCamera(level, ankle).y, WorldToCamera(tilted, ankle).y);
  // Roll +10 deg: the image's right axis points slightly down in W.
  SensorPlacement rolled = level;
  rolled.roll_deg = 10.0;
  CameraRotation(rolled, R);
  EXPECT_NEAR(R[6], -std::sin(10.0 * std::numbers::pi / 180.0), 1e-15);
  // Without tilt, the camera of heading yaw has the closed form: image right (sin, -cos, 0),
  // image down (0, 0, -1), optical axis (cos, sin, 0) (columns of R_WC), with exact zeros.
  for (const double yaw_deg : {0.0, 37.0, 90.0, 200.0}) {
    SensorPlacement flat = level;
    flat.yaw_deg = yaw_deg;
    CameraRotation(flat, R);
    const double yaw_rad = yaw_deg * std::numbers::pi / 180.0;
    EXPECT_NEAR(R[0], std::sin(yaw_rad), 1e-15) << yaw_deg;
    EXPECT_NEAR(R[3], -std::cos(yaw_rad), 1e-15) << yaw_deg;
    EXPECT_NEAR(R[2], std::cos(yaw_rad), 1e-15) << yaw_deg;
    EXPECT_NEAR(R[5], std::sin(yaw_rad), 1e-15) << yaw_deg;
    EXPECT_EQ(R[6], 0.0) << yaw_deg;  // the image's right axis is horizontal
    EXPECT_EQ(R[8], 0.0) << yaw_deg;  // the optical axis is horizontal
    EXPECT_EQ(R[1], 0.0) << yaw_deg;
    EXPECT_EQ(R[4], 0.0) << yaw_deg;
    EXPECT_EQ(R[7], -1.0) << yaw_deg;  // the image's down axis is world down
  }
}

// A placement's own problems: the loader and the server ask the same function.
TEST(RigGeometryTest, PlacementProblemsNameTheFieldAndTheValue) {
  SensorPlacement sensor = testing::PaperLikeGeometry().sensors[0];
  EXPECT_TRUE(sensor.Problems().empty());
  sensor.pitch_deg = 89.0;  // a bound is accepted
  sensor.roll_deg = -180.0;
  sensor.yaw_deg = 720.0;
  EXPECT_TRUE(sensor.Problems().empty());
  sensor.pitch_deg = 89.5;
  ASSERT_EQ(sensor.Problems().size(), 1u);
  EXPECT_EQ(sensor.Problems()[0].field, "pitch_deg");
  EXPECT_EQ(sensor.Problems()[0].message, "must be between -89 and 89, got 89.5");
  sensor.pitch_deg = 0.0;
  sensor.intrinsics.cx_px = 600.0;  // off the 512 px wide image
  ASSERT_EQ(sensor.Problems().size(), 1u);
  EXPECT_EQ(sensor.Problems()[0].field, "intrinsics.cx_px");
  sensor.intrinsics = {};
  sensor.name.clear();
  sensor.p_WC_m.z = 1001.0;
  ASSERT_EQ(sensor.Problems().size(), 2u);
  EXPECT_EQ(sensor.Problems()[0].field, "name");
  EXPECT_EQ(sensor.Problems()[1].field, "position_m");
}

}  // namespace
}  // namespace trigait::rig
