#include "rig/measurement.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <stdexcept>
#include <string>
#include <utility>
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

// The factory lens with tangential terms too, and the same camera in OpenCV's terms.
core::CameraIntrinsics TangentialLens() {
  core::CameraIntrinsics k = FactoryLens();
  k.p1 = 0.002;
  k.p2 = -0.001;
  return k;
}
cv::Matx33d CvCamera(const core::CameraIntrinsics& k) {
  return {k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1};
}
cv::Matx<double, 1, 5> CvDistortion(const core::CameraIntrinsics& k) {
  return {k.k1, k.k2, k.p1, k.p2, k.k3};
}

// core::ProjectToPixel is OpenCV's projection (cv::projectPoints, same coefficients) to
// 1e-9 px, tangential terms included, over points spread across the image.
TEST(MeasurementTest, TheCameraModelProjectsAsOpenCvDoes) {
  const core::CameraIntrinsics k = TangentialLens();
  std::vector<cv::Point3d> points;
  for (double x = -1.2; x <= 1.2; x += 0.3) {
    for (double y = -1.0; y <= 1.0; y += 0.25) points.push_back({x, y, 2.0});
  }
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CvCamera(k), CvDistortion(k),
                    expected);
  ASSERT_EQ(expected.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    double u = 0.0, v = 0.0;
    core::ProjectToPixel(k, {points[i].x, points[i].y, points[i].z}, u, v);
    EXPECT_NEAR(u, expected[i].x, 1e-9) << i;
    EXPECT_NEAR(v, expected[i].y, 1e-9) << i;
  }
}

// The lens's inverse (Newton, core::UndistortNormalized) gives what OpenCV's undistortPoints
// gives iterated to 1e-12, over the whole image and beyond its edges, to 1e-10; a pinhole is
// the identity.
TEST(MeasurementTest, TheLensIsUndoneAsOpenCvUndoesIt) {
  const core::CameraIntrinsics k = TangentialLens();
  std::vector<cv::Point2d> pixels;
  for (double u = -20.0; u <= 531.0; u += 18.3) {
    for (double v = -20.0; v <= 443.0; v += 17.1) pixels.emplace_back(u, v);
  }
  std::vector<cv::Point2d> expected;
  cv::undistortPoints(
      pixels, expected, CvCamera(k), CvDistortion(k), cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  ASSERT_EQ(expected.size(), pixels.size());
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    double x = 0.0, y = 0.0;
    core::UndistortNormalized(k, (pixels[i].x - k.cx_px) / k.fx_px,
                              (pixels[i].y - k.cy_px) / k.fy_px, x, y);
    EXPECT_NEAR(x, expected[i].x, 1e-10) << pixels[i].x << "," << pixels[i].y;
    EXPECT_NEAR(y, expected[i].y, 1e-10) << pixels[i].x << "," << pixels[i].y;
    // And back through the model.
    double x_d = 0.0, y_d = 0.0;
    core::DistortNormalized(k, x, y, x_d, y_d);
    EXPECT_NEAR(x_d, (pixels[i].x - k.cx_px) / k.fx_px, 1e-13);
    EXPECT_NEAR(y_d, (pixels[i].y - k.cy_px) / k.fy_px, 1e-13);
  }
  double x = 0.0, y = 0.0;
  core::UndistortNormalized(core::CameraIntrinsics::Pinhole(), 0.3, -0.2, x, y);
  EXPECT_EQ(x, 0.3);
  EXPECT_EQ(y, -0.2);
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

// --- The band median (depth_source: patch_band_median) ---

// A leg seen across a 20 x 20 patch at (100, 100) (u, v in [90, 109]): the body in columns
// 95-105, its depth rising 10 mm per column from the middle (3000 mm at u = 100, 3050 at the
// silhouette), an occluder nearer (columns 90-92 at 2600 mm) and background behind (columns
// 93-94 and 106-109 at 4200 mm). Sorted, the body's 220 pixels are 3000 x 20, 3010 x 40,
// 3020 x 40, 3030 x 40, 3040 x 40, 3050 x 40: the 110th and 111th are 3030, its median.
constexpr double kLegMedianMm = 3030.0;
core::SensorFrame LegFrame() {
  core::SensorFrame f = EmptyFrame();
  for (int v = 90; v < 110; ++v) {
    for (int u = 90; u < 110; ++u) {
      std::uint16_t mm = 4200;
      if (u <= 92) mm = 2600;
      if (u >= 95 && u <= 105) mm = static_cast<std::uint16_t>(3000 + 10 * std::abs(u - 100));
      Set(f, u, v, mm);
    }
  }
  return f;
}

MeasurementConfig BandMedian(MeasurementConfig::BandReference reference) {
  MeasurementConfig config;
  config.depth_source = MeasurementConfig::DepthSource::kPatchBandMedian;
  config.band_reference = reference;
  config.band_half_width_mm = 150.0;
  config.centre_offset_mm = {.hip = 0.0, .knee = 0.0, .ankle = 0.0, .target = 0.0};  // the surface
  return config;
}

// Either reference keeps the body's pixels and nothing else: its median to the mm, where the
// paper's mean is pulled 285 mm off by the background and the occluder.
TEST(MeasurementTest, BandMedianReturnsTheBodysDepthThroughBackgroundAndOccluders) {
  core::SensorFrame f = LegFrame();
  f.joints = {Joint(100.2, 99.7, 3.08)};  // the tracker's centre, behind the surface
  for (const auto reference : {MeasurementConfig::BandReference::kTrackerDepth,
                               MeasurementConfig::BandReference::kDensestCluster}) {
    int valid = 0;
    EXPECT_EQ(PatchBandMedianDepthMm(f.depth, 100, 100, 20, reference, 3080.0, 150.0, valid),
              kLegMedianMm);
    EXPECT_EQ(valid, 220);
    const auto m = MeasureJoints(f, core::CameraIntrinsics::Pinhole(), BandMedian(reference));
    ASSERT_EQ(m.size(), 1u);
    EXPECT_EQ(m[0].state, core::TrackingState::kTracked);
    EXPECT_NEAR(m[0].depth_m, kLegMedianMm * 1e-3, 1e-12);
    EXPECT_EQ(m[0].patch_valid_px, 220);
    EXPECT_NEAR(m[0].tracker_depth_m, 3.08, 1e-12);
  }
  // The paper's mean of the same patch: (666000 + 60 x 2600 + 120 x 4200) / 400 = 3315 mm (the
  // body's 220 pixels sum to 666000 mm).
  const auto paper = MeasureJoints(f, core::CameraIntrinsics::Pinhole(), MeasurementConfig{});
  ASSERT_EQ(paper.size(), 1u);
  EXPECT_EQ(paper[0].patch_valid_px, 400);
  EXPECT_NEAR(paper[0].depth_m, 3.315, 1e-12);
}

// The tracker's reference rejects an occluder that fills most of the patch (the densest
// cluster would take it); the densest cluster ignores a tracker depth that is far off.
TEST(MeasurementTest, TheTwoReferencesDifferWhereTheyShould) {
  core::SensorFrame f = EmptyFrame();
  // 300 pixels of an occluder at 2500 mm, 99 of the body at 3100 mm, one zero.
  for (int v = 90; v < 110; ++v) {
    for (int u = 90; u < 110; ++u) Set(f, u, v, (v - 90) * 20 + (u - 90) < 300 ? 2500 : 3100);
  }
  Set(f, 109, 109, 0);
  int valid = 0;
  EXPECT_EQ(
      PatchBandMedianDepthMm(f.depth, 100, 100, 20, MeasurementConfig::BandReference::kTrackerDepth,
                             3150.0, 150.0, valid),
      3100.0);
  EXPECT_EQ(valid, 99);
  EXPECT_EQ(PatchBandMedianDepthMm(f.depth, 100, 100, 20,
                                   MeasurementConfig::BandReference::kDensestCluster, 3150.0, 150.0,
                                   valid),
            2500.0);
  EXPECT_EQ(valid, 300);
  // The densest cluster does not read the tracker's depth at all.
  EXPECT_EQ(PatchBandMedianDepthMm(f.depth, 100, 100, 20,
                                   MeasurementConfig::BandReference::kDensestCluster, std::nan(""),
                                   150.0, valid),
            2500.0);
}

// Of two equally dense intervals the nearer is the body's; the band's edges are inclusive; an
// even count gives the mean of the two middle depths.
TEST(MeasurementTest, DensestClusterTiesGoToTheNearerAndEvenCountsAverage) {
  core::SensorFrame f = EmptyFrame();
  // 5 x 5 patch at (10, 10): 12 pixels at 3000 and 3001, 12 at 3600, one zero.
  int n = 0;
  for (int v = 8; v <= 12; ++v) {
    for (int u = 8; u <= 12; ++u, ++n) {
      Set(f, u, v, static_cast<std::uint16_t>(n < 12 ? 3000 + n % 2 : (n < 24 ? 3600 : 0)));
    }
  }
  int valid = 0;
  EXPECT_EQ(
      PatchBandMedianDepthMm(f.depth, 10, 10, 5, MeasurementConfig::BandReference::kDensestCluster,
                             0.0, 100.0, valid),
      3000.5);
  EXPECT_EQ(valid, 12);
  // Tracker band [3500, 3600]: the edge pixel is in it.
  EXPECT_EQ(
      PatchBandMedianDepthMm(f.depth, 10, 10, 5, MeasurementConfig::BandReference::kTrackerDepth,
                             3550.0, 50.0, valid),
      3600.0);
  EXPECT_EQ(valid, 12);
  // A band wide enough for both: the 24 depths' middle two are 3001 and 3600.
  EXPECT_EQ(
      PatchBandMedianDepthMm(f.depth, 10, 10, 5, MeasurementConfig::BandReference::kTrackerDepth,
                             3300.0, 400.0, valid),
      0.5 * (3001.0 + 3600.0));
  EXPECT_EQ(valid, 24);
}

// The correction moves the surface R farther along the pixel's ray: the range grows by exactly
// R (Eq. 2: r = D sqrt(1 + tan^2 theta_1 + tan^2 theta_2)), so D grows by R / sqrt(1 + ...);
// adding R to D would be 10 mm too far here (the pixel is 30 deg off the axis). Each joint
// kind takes its own offset.
TEST(MeasurementTest, TheCentreOffsetIsAddedAlongTheRay) {
  const core::CameraIntrinsics k = core::CameraIntrinsics::Pinhole();
  core::SensorFrame f = EmptyFrame();
  std::fill(f.depth.depth_mm.begin(), f.depth.depth_mm.end(), 3000);
  const double u = k.cx_px + k.fx_px * std::tan(30.0 * std::numbers::pi / 180.0);
  const double v = k.cy_px - 40.0;
  MeasurementConfig config = BandMedian(MeasurementConfig::BandReference::kTrackerDepth);
  config.centre_offset_mm = {.hip = 120.0, .knee = 75.0, .ankle = 50.0, .target = 5.0};
  const std::pair<core::JointId, double> cases[] = {{core::JointId::kHipRight, 120.0},
                                                    {core::JointId::kKneeLeft, 75.0},
                                                    {core::JointId::kAnkleRight, 50.0},
                                                    {core::JointId::kTarget, 5.0}};
  for (const auto& [joint, offset_mm] : cases) {
    EXPECT_EQ(CentreOffsetMmOf(config.centre_offset_mm, joint), offset_mm);
    f.joints = {Joint(u, v, 3.05)};
    f.joints[0].joint = joint;
    const auto m = MeasureJoints(f, k, config);
    ASSERT_EQ(m.size(), 1u);
    ASSERT_EQ(m[0].state, core::TrackingState::kTracked);
    const double s = std::sqrt(1.0 + std::pow(std::tan(m[0].theta1_rad), 2) +
                               std::pow(std::tan(m[0].theta2_rad), 2));
    EXPECT_NEAR(m[0].depth_m * s - 3.0 * s, offset_mm * 1e-3, 1e-12);
    EXPECT_NEAR(m[0].depth_m, 3.0 + offset_mm * 1e-3 / s, 1e-12);
    EXPECT_GT(s, 1.15);  // 30 deg and more off the axis: adding R to D would differ
  }
  // The paper's mean and the tracker's z take no offset.
  f.joints = {Joint(u, v, 3.05)};
  for (const auto source : {MeasurementConfig::DepthSource::kDepthPatch,
                            MeasurementConfig::DepthSource::kTrackerJoint}) {
    config.depth_source = source;
    const auto m = MeasureJoints(f, k, config);
    ASSERT_EQ(m.size(), 1u);
    EXPECT_NEAR(m[0].depth_m, source == MeasurementConfig::DepthSource::kDepthPatch ? 3.0 : 3.05,
                1e-12);
  }
}

// With the tracker's reference the band is centred where the tracker's centre puts the surface,
// z_t - R / s: a centre 220 mm behind the leg's median finds the leg with R = 200 mm and a band
// of +/-100 mm, and finds nothing with R = 0 (the band [3150, 3350] holds no pixel).
TEST(MeasurementTest, TheTrackersBandIsCentredOnTheSurfaceItsCentreImplies) {
  const core::CameraIntrinsics k = core::CameraIntrinsics::Pinhole();
  core::SensorFrame f = LegFrame();
  f.joints = {Joint(100.0, 100.0, 3.25)};
  MeasurementConfig config = BandMedian(MeasurementConfig::BandReference::kTrackerDepth);
  config.band_half_width_mm = 100.0;
  config.centre_offset_mm.knee = 200.0;
  const auto m = MeasureJoints(f, k, config);
  ASSERT_EQ(m.size(), 1u);
  ASSERT_EQ(m[0].state, core::TrackingState::kTracked);
  EXPECT_EQ(m[0].patch_valid_px, 220);
  const double x = (100.0 - k.cx_px) / k.fx_px, y = (100.0 - k.cy_px) / k.fy_px;
  EXPECT_NEAR(m[0].depth_m, (kLegMedianMm + 200.0 / std::sqrt(1.0 + x * x + y * y)) * 1e-3, 1e-12);
  config.centre_offset_mm.knee = 0.0;
  const auto unshifted = MeasureJoints(f, k, config);
  ASSERT_EQ(unshifted.size(), 1u);
  EXPECT_EQ(unshifted[0].state, core::TrackingState::kNotTracked);
}

// An empty band (no pixel within w of the tracker's depth), an all-zero patch or a tracker
// depth that is not a depth make the joint NotTracked with D = 0, like the paper's all-zero
// patch; nothing is NaN.
TEST(MeasurementTest, AnEmptyBandForcesNotTracked) {
  const auto expect_not_tracked = [](const core::SensorFrame& f, const MeasurementConfig& c) {
    const auto m = MeasureJoints(f, core::CameraIntrinsics::Pinhole(), c);
    ASSERT_EQ(m.size(), 1u);
    EXPECT_EQ(m[0].state, core::TrackingState::kNotTracked);
    EXPECT_EQ(m[0].depth_m, 0.0);
    EXPECT_EQ(m[0].patch_valid_px, 0);
    EXPECT_EQ(m[0].theta1_rad, 0.0);
    EXPECT_EQ(m[0].theta2_rad, 0.0);
  };
  const MeasurementConfig tracker = BandMedian(MeasurementConfig::BandReference::kTrackerDepth);
  const MeasurementConfig cluster = BandMedian(MeasurementConfig::BandReference::kDensestCluster);
  core::SensorFrame f = LegFrame();
  // The leg's nearest pixels are 2600 and farthest 4200: [3450, 3750] holds none.
  f.joints = {Joint(100.0, 100.0, 3.6)};
  expect_not_tracked(f, tracker);
  // The tracker's depth behind the camera, or not a number.
  f.joints = {Joint(100.0, 100.0, -3.0)};
  expect_not_tracked(f, tracker);
  f.joints = {Joint(100.0, 100.0, std::nan(""))};
  expect_not_tracked(f, tracker);
  // The densest cluster still measures that joint (it needs only the pixel).
  const auto measured = MeasureJoints(f, core::CameraIntrinsics::Pinhole(), cluster);
  ASSERT_EQ(measured.size(), 1u);
  EXPECT_NEAR(measured[0].depth_m, kLegMedianMm * 1e-3, 1e-12);
  EXPECT_EQ(measured[0].tracker_depth_m, 0.0);
  // No return anywhere in the patch: both references have nothing.
  core::SensorFrame zeros = EmptyFrame();
  Set(zeros, 300, 300, 2500);  // far away from the joint
  zeros.joints = {Joint(100.0, 100.0, 2.5)};
  expect_not_tracked(zeros, tracker);
  expect_not_tracked(zeros, cluster);
  // An image whose data does not match its size.
  core::SensorFrame broken = EmptyFrame();
  broken.depth.depth_mm.resize(10, 1000);
  broken.joints = {Joint(5.0, 5.0, 1.0)};
  expect_not_tracked(broken, tracker);
  expect_not_tracked(broken, cluster);
}

// Zeros never enter the band; the patch is clipped at the image's borders as the paper's is.
TEST(MeasurementTest, BandMedianSkipsZerosAndIsClippedAtTheBorders) {
  core::SensorFrame f = EmptyFrame();
  int valid = 0;
  // One pixel with a return among 399 zeros.
  Set(f, 105, 95, 2750);
  for (const auto reference : {MeasurementConfig::BandReference::kTrackerDepth,
                               MeasurementConfig::BandReference::kDensestCluster}) {
    EXPECT_EQ(PatchBandMedianDepthMm(f.depth, 100, 100, 20, reference, 2800.0, 150.0, valid),
              2750.0);
    EXPECT_EQ(valid, 1);
  }
  // Corner (0, 0): [-10, 9]^2 clipped to [0, 9]^2, 100 pixels; 49 of them ([0, 6]^2) nearer.
  std::fill(f.depth.depth_mm.begin(), f.depth.depth_mm.end(), 2000);
  for (int v = 0; v <= 6; ++v) {
    for (int u = 0; u <= 6; ++u) Set(f, u, v, 1500);
  }
  EXPECT_EQ(
      PatchBandMedianDepthMm(f.depth, 0, 0, 20, MeasurementConfig::BandReference::kTrackerDepth,
                             2000.0, 100.0, valid),
      2000.0);
  EXPECT_EQ(valid, 51);
  EXPECT_EQ(
      PatchBandMedianDepthMm(f.depth, 0, 0, 20, MeasurementConfig::BandReference::kDensestCluster,
                             0.0, 100.0, valid),
      2000.0);
  EXPECT_EQ(valid, 51);
  // Bottom-right corner (511, 423): 11 x 11 pixels.
  EXPECT_EQ(
      PatchBandMedianDepthMm(f.depth, 511, 423, 20,
                             MeasurementConfig::BandReference::kDensestCluster, 0.0, 100.0, valid),
      2000.0);
  EXPECT_EQ(valid, 121);
  // Entirely off the image.
  EXPECT_EQ(
      PatchBandMedianDepthMm(f.depth, -50, 10, 20,
                             MeasurementConfig::BandReference::kDensestCluster, 0.0, 100.0, valid),
      0.0);
  EXPECT_EQ(valid, 0);
  // A joint on the corner pixel through MeasureJoints.
  f.joints = {Joint(0.2, -0.3, 2.05)};
  const auto m = MeasureJoints(f, core::CameraIntrinsics::Pinhole(),
                               BandMedian(MeasurementConfig::BandReference::kTrackerDepth));
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].state, core::TrackingState::kTracked);
  EXPECT_NEAR(m[0].depth_m, 2.0, 1e-12);
  EXPECT_EQ(m[0].patch_valid_px, 51);
}

// Every new key is range-checked, named as in scenario files.
TEST(MeasurementTest, BandAndOffsetProblemsNameTheirField) {
  const auto first_field = [](const MeasurementConfig& c) {
    const core::ConfigProblems problems = c.Problems();
    return problems.empty() ? std::string() : problems.front().field;
  };
  EXPECT_EQ(first_field(MeasurementConfig{}), "");
  MeasurementConfig config;
  config.band_half_width_mm = 0.5;
  EXPECT_EQ(first_field(config), "band_half_width_mm");
  config.band_half_width_mm = std::nan("");
  EXPECT_EQ(first_field(config), "band_half_width_mm");
  config.band_half_width_mm = 2001.0;
  EXPECT_EQ(first_field(config), "band_half_width_mm");
  EXPECT_EQ(config.Problems().front().message, "must be between 1 and 2000, got 2001");
  config = MeasurementConfig{};
  config.centre_offset_mm.hip = -1.0;
  EXPECT_EQ(first_field(config), "centre_offset_mm.hip");
  config = MeasurementConfig{};
  config.centre_offset_mm.knee = 501.0;
  EXPECT_EQ(first_field(config), "centre_offset_mm.knee");
  config = MeasurementConfig{};
  config.centre_offset_mm.ankle = std::numeric_limits<double>::infinity();
  EXPECT_EQ(first_field(config), "centre_offset_mm.ankle");
  config = MeasurementConfig{};
  config.centre_offset_mm.target = -0.1;
  EXPECT_EQ(first_field(config), "centre_offset_mm.target");
  EXPECT_THROW(MeasureJoints(EmptyFrame(), core::CameraIntrinsics::Pinhole(), config),
               std::invalid_argument);
}

// The paper's measurement stays the default.
TEST(MeasurementTest, ThePapersPatchMeanIsTheDefault) {
  EXPECT_EQ(MeasurementConfig{}.depth_source, MeasurementConfig::DepthSource::kDepthPatch);
  EXPECT_EQ(MeasurementConfig{}.patch_px, 20);
}

}  // namespace
}  // namespace trigait::rig
