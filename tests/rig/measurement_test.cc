#include "rig/measurement.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <stdexcept>
#include <vector>

#include "rig/rig_geometry.h"
#include "tests/rig/rig_fakes.h"

namespace trigait::rig {
namespace {

core::SensorFrame EmptyFrame(int width = 512, int height = 424) {
  core::SensorFrame f;
  f.depth.width_px = width;
  f.depth.height_px = height;
  f.depth.depth_mm.assign(static_cast<std::size_t>(width * height), 0);
  return f;
}

void Set(core::SensorFrame& f, int u, int v, std::uint16_t mm) {
  f.depth.depth_mm[static_cast<std::size_t>(v * f.depth.width_px + u)] = mm;
}

core::TrackedJoint Joint(double u, double v, double z = 3.0) {
  core::TrackedJoint j;
  j.joint = core::JointId::kKneeLeft;
  j.state = core::TrackingState::kTracked;
  j.u_px = u;
  j.v_px = v;
  j.p_CJ_m = {0.1, 0.2, z};
  return j;
}

TEST(MeasurementTest, PatchMeanExcludesZeros) {
  core::SensorFrame f = EmptyFrame();
  // A 20x20 patch at (100, 100) spans u, v in [90, 109]: half at 3000 mm, two pixels at 3100,
  // the rest 0 (no return).
  for (int v = 90; v < 110; ++v) {
    for (int u = 90; u < 100; ++u) Set(f, u, v, 3000);
  }
  Set(f, 105, 105, 3100);
  Set(f, 109, 109, 3100);
  Set(f, 110, 100, 9999);  // just outside the patch
  Set(f, 89, 100, 9999);   // just outside the patch
  int valid = 0;
  const double expected_mm = (200 * 3000.0 + 2 * 3100.0) / 202.0;
  EXPECT_NEAR(PatchMeanDepthMm(f.depth, 100, 100, 20, valid), expected_mm, 1e-9);
  EXPECT_EQ(valid, 202);

  f.joints = {Joint(100.3, 99.6)};
  const auto m = MeasureJoints(f, core::CameraIntrinsics::Pinhole(), MeasurementConfig{});
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].state, core::TrackingState::kTracked);
  EXPECT_EQ(m[0].patch_valid_px, 202);
  EXPECT_NEAR(m[0].depth_m, expected_mm / 1000.0, 1e-12);
}

TEST(MeasurementTest, PatchIsClippedAtTheImageBorders) {
  core::SensorFrame f = EmptyFrame();
  std::fill(f.depth.depth_mm.begin(), f.depth.depth_mm.end(), 2000);
  int valid = 0;
  // Corner (0, 0): u, v in [-10, 9] clipped to [0, 9]: 100 pixels.
  EXPECT_DOUBLE_EQ(PatchMeanDepthMm(f.depth, 0, 0, 20, valid), 2000.0);
  EXPECT_EQ(valid, 100);
  // Bottom-right corner (511, 423): [501, 520] x [413, 432] clipped: 11 x 11.
  EXPECT_DOUBLE_EQ(PatchMeanDepthMm(f.depth, 511, 423, 20, valid), 2000.0);
  EXPECT_EQ(valid, 121);
  // An odd side is symmetric: 5 x 5 around (3, 3) is [1, 5]^2.
  EXPECT_DOUBLE_EQ(PatchMeanDepthMm(f.depth, 3, 3, 5, valid), 2000.0);
  EXPECT_EQ(valid, 25);
  // Entirely off the image: nothing valid.
  EXPECT_EQ(PatchMeanDepthMm(f.depth, -50, 10, 20, valid), 0.0);
  EXPECT_EQ(valid, 0);
}

// Documented choice: an all-zero patch (no return anywhere) makes the depth invalid, and the
// joint is reported with its state forced to kNotTracked and D = 0.
TEST(MeasurementTest, AllZeroPatchForcesNotTracked) {
  core::SensorFrame f = EmptyFrame();
  Set(f, 300, 300, 2500);  // far away from the joint
  f.joints = {Joint(100.0, 100.0)};
  const auto m = MeasureJoints(f, core::CameraIntrinsics::Pinhole(), MeasurementConfig{});
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].state, core::TrackingState::kNotTracked);
  EXPECT_EQ(m[0].depth_m, 0.0);
  EXPECT_EQ(m[0].patch_valid_px, 0);
}

TEST(MeasurementTest, AnglesFollowThePinholeModel) {
  core::SensorFrame f = EmptyFrame();
  std::fill(f.depth.depth_mm.begin(), f.depth.depth_mm.end(), 3000);
  const core::CameraIntrinsics k = core::CameraIntrinsics::Pinhole();
  f.joints = {Joint(k.cx_px + 100.0, k.cy_px - 50.0)};
  const auto m = MeasureJoints(f, k, MeasurementConfig{});
  ASSERT_EQ(m.size(), 1u);
  EXPECT_NEAR(m[0].theta1_rad, std::atan(100.0 / k.fx_px), 1e-15);
  EXPECT_NEAR(m[0].theta2_rad, std::atan(50.0 / k.fy_px), 1e-15);  // above centre: positive
}

// The Kinect v2 factory example's lens (SENSOR_MODEL.md).
core::CameraIntrinsics FactoryLens() {
  core::CameraIntrinsics k = core::CameraIntrinsics::Pinhole();
  k.k1 = 0.0905474;
  k.k2 = -0.26819;
  k.k3 = 0.0950862;
  return k;
}

// core::ProjectToPixel is OpenCV's projection (cv::projectPoints, same coefficients) to
// 1e-9 px, tangential terms included, over points spread across the image.
TEST(MeasurementTest, TheCameraModelProjectsAsOpenCvDoes) {
  core::CameraIntrinsics k = FactoryLens();
  k.p1 = 0.002;
  k.p2 = -0.001;
  std::vector<cv::Point3d> points;
  for (double x = -1.2; x <= 1.2; x += 0.3) {
    for (double y = -1.0; y <= 1.0; y += 0.25) points.push_back({x, y, 2.0});
  }
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                    cv::Matx33d(k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1),
                    cv::Matx<double, 1, 5>(k.k1, k.k2, k.p1, k.p2, k.k3), expected);
  ASSERT_EQ(expected.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    double u = 0.0, v = 0.0;
    core::ProjectToPixel(k, {points[i].x, points[i].y, points[i].z}, u, v);
    EXPECT_NEAR(u, expected[i].x, 1e-9) << i;
    EXPECT_NEAR(v, expected[i].y, 1e-9) << i;
  }
}

// Through a distorting lens the client undoes the distortion before its angles: a joint the
// tracker reports at its distorted pixel gives theta1 = atan(x / z), theta2 = atan(-y / z) of
// the true direction to 1e-9 rad. A client that ignored the lens (the pinhole formula on the
// same pixel) is wrong at the image's edges: measured 0.48 deg (25 mm across the ray at 3 m)
// for these points, bound > 0.3 deg; near the centre both agree to 0.01 deg.
TEST(MeasurementTest, TheClientUndistortsTheJointsPixel) {
  const core::CameraIntrinsics lens = FactoryLens();
  core::SensorFrame f = EmptyFrame();
  for (std::uint16_t& d : f.depth.depth_mm) d = 3000;
  double worst_ignoring_rad = 0.0;
  for (const core::Vec3 p_C : {core::Vec3{0.01, -0.02, 3.0}, core::Vec3{1.9, 0.3, 3.0},
                               core::Vec3{-1.8, -1.4, 3.0}, core::Vec3{0.7, 1.5, 3.0}}) {
    core::TrackedJoint joint = Joint(0.0, 0.0);
    joint.p_CJ_m = p_C;
    core::ProjectToPixel(lens, p_C, joint.u_px, joint.v_px);
    ASSERT_GT(joint.u_px, 0.0);
    ASSERT_LT(joint.u_px, 511.0);
    ASSERT_GT(joint.v_px, 0.0);
    ASSERT_LT(joint.v_px, 423.0);
    f.joints = {joint};
    const auto m = MeasureJoints(f, lens, MeasurementConfig{});
    ASSERT_EQ(m.size(), 1u);
    ASSERT_EQ(m[0].state, core::TrackingState::kTracked);
    EXPECT_NEAR(m[0].theta1_rad, std::atan(p_C.x / p_C.z), 1e-9);
    EXPECT_NEAR(m[0].theta2_rad, std::atan(-p_C.y / p_C.z), 1e-9);
    const auto ignoring = MeasureJoints(f, core::CameraIntrinsics::Pinhole(), MeasurementConfig{});
    worst_ignoring_rad =
        std::max({worst_ignoring_rad, std::abs(ignoring[0].theta1_rad - std::atan(p_C.x / p_C.z)),
                  std::abs(ignoring[0].theta2_rad - std::atan(-p_C.y / p_C.z))});
    if (std::abs(p_C.x) < 0.1) {
      EXPECT_NEAR(ignoring[0].theta1_rad, m[0].theta1_rad, 0.01 * std::numbers::pi / 180.0);
    }
  }
  EXPECT_GT(worst_ignoring_rad, 0.3 * std::numbers::pi / 180.0);
}

TEST(MeasurementTest, TrackerJointModeUsesTheCameraSpaceZ) {
  core::SensorFrame f = EmptyFrame();  // all zero: the patch would be invalid
  f.joints = {Joint(200.0, 150.0, 3.456)};
  MeasurementConfig config;
  config.depth_source = MeasurementConfig::DepthSource::kTrackerJoint;
  const auto m = MeasureJoints(f, core::CameraIntrinsics::Pinhole(), config);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].state, core::TrackingState::kTracked);
  EXPECT_DOUBLE_EQ(m[0].depth_m, 3.456);
  EXPECT_EQ(m[0].patch_valid_px, 0);
  // A joint behind the camera has no valid depth.
  f.joints = {Joint(200.0, 150.0, -1.0)};
  const auto behind = MeasureJoints(f, core::CameraIntrinsics::Pinhole(), config);
  ASSERT_EQ(behind.size(), 1u);
  EXPECT_EQ(behind[0].state, core::TrackingState::kNotTracked);
}

TEST(MeasurementTest, ProjectedKnownPointIsRecoveredInCameraFrame) {
  // A fake driver's frame of a known world point: D tan theta_1 = x_C, -D tan theta_2 = y_C.
  testing::FakeWorld world;
  testing::FakeClock clock(world);
  const RigGeometry g = testing::PaperLikeGeometry();
  const core::Vec3 p_W{1.4, 2.3, 0.6};
  testing::FakeSensorDriver driver(g.sensors[0], clock, {{core::JointId::kKneeLeft, p_W}});
  const core::SensorFrame frame = driver.MakeFrame(1, 0);
  const core::Vec3 p_C = core::WorldToCamera(g.sensors[0], p_W);
  for (const auto source : {MeasurementConfig::DepthSource::kDepthPatch,
                            MeasurementConfig::DepthSource::kTrackerJoint}) {
    MeasurementConfig config;
    config.depth_source = source;
    const auto m = MeasureJoints(frame, driver.intrinsics(), config);
    ASSERT_EQ(m.size(), 1u);
    ASSERT_EQ(m[0].state, core::TrackingState::kTracked);
    // The patch is the depth rounded to whole mm; the tracker z is exact.
    const double tolerance_m =
        source == MeasurementConfig::DepthSource::kDepthPatch ? 0.5e-3 : 1e-12;
    EXPECT_NEAR(m[0].depth_m, p_C.z, tolerance_m);
    EXPECT_NEAR(m[0].depth_m * std::tan(m[0].theta1_rad), p_C.x, tolerance_m);
    EXPECT_NEAR(-m[0].depth_m * std::tan(m[0].theta2_rad), p_C.y, tolerance_m);
    // Whatever D is, the tracker's depth comes along: with the angles, its exact 3D joint.
    EXPECT_NEAR(m[0].tracker_depth_m, p_C.z, 1e-12);
    EXPECT_NEAR(m[0].tracker_depth_m * std::tan(m[0].theta1_rad), p_C.x, 1e-9);
  }
}

TEST(MeasurementTest, BadInputNeverGivesNaN) {
  core::SensorFrame f = EmptyFrame();
  std::fill(f.depth.depth_mm.begin(), f.depth.depth_mm.end(), 1000);
  f.joints = {Joint(std::nan(""), 10.0), Joint(1e300, 10.0), Joint(-3.0, 10.0), Joint(10, 10)};
  f.joints[3].state = core::TrackingState::kNotTracked;
  const auto measured = MeasureJoints(f, core::CameraIntrinsics::Pinhole(), MeasurementConfig{});
  ASSERT_EQ(measured.size(), 4u);  // one per joint, so that the loop checks each
  for (const auto& m : measured) {
    EXPECT_EQ(m.state, core::TrackingState::kNotTracked);
    EXPECT_EQ(m.depth_m, 0.0);
    EXPECT_EQ(m.theta1_rad, 0.0);
    EXPECT_EQ(m.theta2_rad, 0.0);
  }
  // A depth image whose data does not match its size has no depth.
  core::SensorFrame broken = EmptyFrame();
  broken.depth.depth_mm.resize(10, 1000);
  broken.joints = {Joint(5.0, 5.0)};
  const auto broken_measured =
      MeasureJoints(broken, core::CameraIntrinsics::Pinhole(), MeasurementConfig{});
  ASSERT_EQ(broken_measured.size(), 1u);
  EXPECT_EQ(broken_measured[0].state, core::TrackingState::kNotTracked);
}

TEST(MeasurementTest, RejectsBadConfiguration) {
  MeasurementConfig config;
  config.patch_px = 0;
  EXPECT_THROW(MeasureJoints(EmptyFrame(), core::CameraIntrinsics::Pinhole(), config),
               std::invalid_argument);
  core::CameraIntrinsics k = core::CameraIntrinsics::Pinhole();
  k.fx_px = 0.0;
  EXPECT_THROW(MeasureJoints(EmptyFrame(), k, MeasurementConfig{}), std::invalid_argument);
}

}  // namespace
}  // namespace trigait::rig
