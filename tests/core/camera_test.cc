#include "core/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace trigait::core {
namespace {

// Tilted cameras: a rotation (orthonormal, right-handed), the optical axis pitched as asked,
// roll turning the image's right side down, and the level camera unchanged by zero tilt.
TEST(CameraTest, PitchAndRollTiltTheCamera) {
  SensorPlacement level;
  level.yaw_deg = 90.0;  // looking along +y
  level.p_WC_m = {0.0, 0.0, 2.0};
  SensorPlacement tilted = level;
  tilted.pitch_deg = -20.0;
  double R[9];
  CameraRotation(tilted, R);
  const Vec3 x{R[0], R[3], R[6]}, y{R[1], R[4], R[7]}, z{R[2], R[5], R[8]};
  EXPECT_NEAR(x.Dot(y), 0.0, 1e-15);
  EXPECT_NEAR(y.Dot(z), 0.0, 1e-15);
  EXPECT_NEAR(x.Norm(), 1.0, 1e-15);
  EXPECT_NEAR((x.Cross(y) - z).Norm(), 0.0, 1e-15);  // right-handed
  // The optical axis looks 20 deg down: a point straight ahead of it is on the axis.
  EXPECT_NEAR(z.z, -std::sin(20.0 * std::numbers::pi / 180.0), 1e-15);
  const Vec3 on_axis = tilted.p_WC_m + 3.0 * z;
  const Vec3 p_C = WorldToCamera(tilted, on_axis);
  EXPECT_NEAR(p_C.x, 0.0, 1e-12);
  EXPECT_NEAR(p_C.y, 0.0, 1e-12);
  EXPECT_NEAR(p_C.z, 3.0, 1e-12);
  // The range |p_C| is the same for any tilt (the trilateration's input does not change).
  const Vec3 ankle{0.4, 3.0, 0.1};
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

// A placement's own problems: the loader, the server and the simulation ask the same function.
TEST(CameraTest, PlacementProblemsNameTheFieldAndTheValue) {
  SensorPlacement sensor;
  sensor.name = "k1";
  sensor.p_WC_m = {0.0, 0.0, 1.0};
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

// Brown-Conrady by hand: without coefficients the pinhole; k1 alone scales by 1 + k1 r^2; the
// tangential terms as OpenCV writes them.
// The image's pixels cover [-0.5, w - 0.5) x [-0.5, h - 0.5): the edges, inclusive on the
// left and top, exclusive on the right and bottom; NaN is outside.
TEST(CameraTest, ContainsPixelCoversEachPixelsCell) {
  const CameraIntrinsics k = CameraIntrinsics::Pinhole();  // 512 x 424
  EXPECT_TRUE(k.ContainsPixel(-0.5, -0.5));
  EXPECT_TRUE(k.ContainsPixel(511.49, 423.49));
  EXPECT_FALSE(k.ContainsPixel(511.5, 100.0));
  EXPECT_FALSE(k.ContainsPixel(100.0, 423.5));
  EXPECT_FALSE(k.ContainsPixel(-0.51, 100.0));
  EXPECT_FALSE(k.ContainsPixel(std::nan(""), 100.0));
}

TEST(CameraTest, DistortionFollowsBrownConrady) {
  CameraIntrinsics k = CameraIntrinsics::Pinhole();
  EXPECT_FALSE(k.HasDistortion());
  EXPECT_TRUE(CameraIntrinsics{}.HasDistortion());  // the default is the factory lens
  double u = 0.0, v = 0.0;
  ProjectToPixel(k, {0.3, -0.2, 2.0}, u, v);
  EXPECT_NEAR(u, k.fx_px * 0.15 + k.cx_px, 1e-12);
  EXPECT_NEAR(v, k.fy_px * -0.1 + k.cy_px, 1e-12);
  k.k1 = 0.1;
  EXPECT_TRUE(k.HasDistortion());
  double x_d = 0.0, y_d = 0.0;
  DistortNormalized(k, 0.3, 0.4, x_d, y_d);  // r^2 = 0.25
  EXPECT_NEAR(x_d, 0.3 * 1.025, 1e-15);
  EXPECT_NEAR(y_d, 0.4 * 1.025, 1e-15);
  k = CameraIntrinsics::Pinhole();
  k.p1 = 0.01;
  k.p2 = 0.02;
  DistortNormalized(k, 0.3, 0.4, x_d, y_d);
  EXPECT_NEAR(x_d, 0.3 + 2 * 0.01 * 0.12 + 0.02 * (0.25 + 0.18), 1e-15);
  EXPECT_NEAR(y_d, 0.4 + 0.01 * (0.25 + 0.32) + 2 * 0.02 * 0.12, 1e-15);
}

// The factory example's lens can be undone over the image; one that folds back cannot.
TEST(CameraTest, DistortionThatCannotBeUndoneIsAProblem) {
  CameraIntrinsics k;
  k.k1 = 0.0905474;
  k.k2 = -0.26819;
  k.k3 = 0.0950862;
  EXPECT_TRUE(k.Problems().empty());
  k.k3 = 0.0;  // d rho / dr = 1 + 3 k1 r^2 + 5 k2 r^4 turns negative at r = 0.99
  ASSERT_EQ(k.Problems().size(), 1u);
  EXPECT_EQ(k.Problems()[0].field, "k1");
  k.k3 = 0.0950862;
  k.p1 = 1.5;
  ASSERT_EQ(k.Problems().size(), 1u);
  EXPECT_EQ(k.Problems()[0].field, "p1");
  // A dip inside the image alone: g(s) = 1 - 2.5 s^2 + 1.4 s^3 is 1 at s = 0 and 1.6 at the
  // limit s = 1.9 (1.5 corner radii), -0.18 at its minimum s = 1.19.
  k.p1 = 0.0;
  k.k1 = 0.0;
  k.k2 = -0.5;
  k.k3 = 0.2;
  ASSERT_EQ(k.Problems().size(), 1u);
  EXPECT_EQ(k.Problems()[0].field, "k1");
  k.k2 = -0.3;  // g = 1 - 1.5 s^2 + 1.4 s^3: its minimum, at s = 0.71, is 0.74
  EXPECT_TRUE(k.Problems().empty());
}

}  // namespace
}  // namespace trigait::core
