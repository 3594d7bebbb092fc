#include "sim/depth_artifacts.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace trigait::sim {
namespace {

// A 64 x 48 pinhole camera 1 m above the floor at the origin, looking along +y and 45 deg down.
core::SensorPlacement FloorCamera() {
  core::SensorPlacement sensor;
  sensor.name = "f";
  sensor.p_WC_m = {0.0, 0.0, 1.0};
  sensor.yaw_deg = 90.0;
  sensor.pitch_deg = -45.0;
  sensor.intrinsics = core::CameraIntrinsics::Pinhole();
  sensor.intrinsics.width_px = 64;
  sensor.intrinsics.height_px = 48;
  sensor.intrinsics.cx_px = 31.5;
  sensor.intrinsics.cy_px = 23.5;
  sensor.intrinsics.fx_px = sensor.intrinsics.fy_px = 60.0;
  return sensor;
}

// The floor (z = 0) as the camera's depth image, whole millimetres.
core::DepthImage FloorImage(const core::SensorPlacement& sensor, const PixelRays& rays) {
  core::DepthImage image;
  image.width_px = rays.width_px;
  image.height_px = rays.height_px;
  const core::Vec3 origin = sensor.p_WC_m;
  for (std::size_t i = 0; i < rays.x_over_z.size(); ++i) {
    // The ray's point at z = 1 in W; where the line from the camera through it meets z = 0.
    const core::Vec3 at_1 =
        core::CameraToWorld(sensor, core::Vec3{rays.x_over_z[i], rays.y_over_z[i], 1.0});
    const double t = origin.z / (origin.z - at_1.z);  // camera-frame z of the floor point
    image.depth_mm.push_back(t > 0.0 ? static_cast<std::uint16_t>(std::lround(t * 1000.0)) : 0);
  }
  return image;
}

// Multipath lengthens the floor's depth near the ankle only, by at most bias_mm, falling off
// with the distance: at the floor point 80 mm below the ankle by 20 (1 - 0.08 / 0.15) = 9.3 mm.
TEST(DepthArtifactsTest, MultipathLengthensTheDepthNearTheFootOnly) {
  const core::SensorPlacement sensor = FloorCamera();
  const PixelRays rays = PixelRays::Of(sensor.intrinsics);
  const core::DepthImage floor = FloorImage(sensor, rays);
  // The floor point the centre ray meets: 1 m ahead (45 deg down from 1 m).
  const core::Vec3 ankle_W{0.0, 1.0, 0.08};
  MultipathConfig config;
  core::DepthImage image = floor;
  AddFootFloorMultipath(config, {ankle_W}, sensor, rays, image);
  EXPECT_EQ(image.depth_mm, floor.depth_mm);  // off by default
  config.enabled = true;
  AddFootFloorMultipath(config, {ankle_W}, sensor, rays, image);
  int changed = 0;
  for (std::size_t i = 0; i < image.depth_mm.size(); ++i) {
    const int extra = image.depth_mm[i] - floor.depth_mm[i];
    EXPECT_GE(extra, 0);
    EXPECT_LE(extra, 20);
    if (extra > 0) ++changed;
  }
  EXPECT_GT(changed, 10);
  EXPECT_LT(changed, 400);  // a patch, not the image (3072 pixels)
  // The pixels around the centre (31.5, 23.5) see the floor within a few mm of (0, 1, 0).
  const int centre_extra = image.At(31, 23) - floor.At(31, 23);
  EXPECT_NEAR(centre_extra, 20.0 * (1.0 - 0.08 / 0.15), 1.5);
  EXPECT_EQ(image.At(0, 0), floor.At(0, 0));
}

// Two sensors facing each other 4 m apart share their view; back to back they do not.
TEST(DepthArtifactsTest, ViewsOverlapWhenEitherSeesTheOthersAxis) {
  core::SensorPlacement a;
  a.name = "a";
  a.p_WC_m = {0.0, 0.0, 1.0};
  a.yaw_deg = 90.0;
  core::SensorPlacement b = a;
  b.name = "b";
  b.p_WC_m = {0.0, 4.0, 1.0};
  b.yaw_deg = 270.0;
  EXPECT_TRUE(ViewsOverlap(a, b));
  b.yaw_deg = 90.0;  // b looks away from a: a's axis point (0, 3) is behind b, b's beyond a's 4.5 m
  EXPECT_FALSE(ViewsOverlap(a, b));
}

// The beats disturb their duty's share of time (on a grid of 10000 instants over 5 periods:
// within 0.1 %), each beat separately; a disturbed frame reads long by bias_mm per beat with
// the extra noise (its mean over 3000 pixels within 1 mm: 3.4 standard errors), holes stay 0.
TEST(DepthArtifactsTest, InterferenceBeatsAtItsDutyAndPullsAway) {
  InterferenceConfig config;
  EXPECT_EQ(Interference(config, {0.3}).ActiveBeats(0.0), 0);  // off by default
  config.enabled = true;
  const Interference one(config, {0.3});
  const Interference two(config, {0.3, 0.7});
  int active_one = 0, active_two = 0;
  for (int i = 0; i < 10000; ++i) {
    const double t_s = 5.0 * config.period_s * i / 10000.0;
    active_one += one.ActiveBeats(t_s);
    active_two += two.ActiveBeats(t_s);
  }
  EXPECT_NEAR(active_one / 10000.0, config.duty, 0.001);
  EXPECT_NEAR(active_two / 10000.0, 2.0 * config.duty, 0.002);
  // Phase 0.3: disturbed while t / period + 0.3 mod 1 < 0.2, i.e. t in [1.4, 1.8) s.
  EXPECT_EQ(one.ActiveBeats(1.5), 1);
  EXPECT_EQ(one.ActiveBeats(1.0), 0);
  core::DepthImage image;
  image.width_px = 60;
  image.height_px = 50;
  image.depth_mm.assign(3000, 2000);
  image.depth_mm[7] = 0;
  const core::CounterRng draws = core::CounterRng(4, "test interference").ForItem(0);
  one.Apply(1.5, draws, image);
  double sum = 0.0;
  for (std::size_t i = 0; i < image.depth_mm.size(); ++i) {
    if (i != 7) sum += image.depth_mm[i];
  }
  EXPECT_NEAR(sum / 2999.0, 2000.0 + config.bias_mm, 1.0);
  EXPECT_EQ(image.depth_mm[7], 0);
  core::DepthImage quiet = image;
  one.Apply(1.0, draws, quiet);
  EXPECT_EQ(quiet.depth_mm, image.depth_mm);
}

TEST(DepthArtifactsTest, ConfigProblemsNameTheField) {
  MultipathConfig multipath;
  multipath.radius_m = 0.0;
  ASSERT_EQ(multipath.Problems().size(), 1u);
  EXPECT_EQ(multipath.Problems()[0].field, "radius_m");
  InterferenceConfig interference;
  interference.duty = 1.5;
  ASSERT_EQ(interference.Problems().size(), 1u);
  EXPECT_EQ(interference.Problems()[0].field, "duty");
  EXPECT_THROW(Interference(interference, {0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace trigait::sim
