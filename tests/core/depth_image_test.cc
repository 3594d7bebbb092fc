#include <gtest/gtest.h>

#include "core/sensor_frame.h"

namespace trigait::core {
namespace {

TEST(DepthImageTest, AtIsRowMajorWithRowZeroAtTheTop) {
  // 3 columns x 2 rows, each pixel holding 10 v + u.
  DepthImage image;
  image.width_px = 3;
  image.height_px = 2;
  image.depth_mm = {0, 1, 2, 10, 11, 12};
  EXPECT_EQ(image.At(0, 0), 0);
  EXPECT_EQ(image.At(2, 0), 2);
  EXPECT_EQ(image.At(0, 1), 10);
  EXPECT_EQ(image.At(1, 1), 11);
  EXPECT_EQ(image.At(2, 1), 12);
}

TEST(SensorFrameTest, DeviceTickAndDefaults) {
  // libfreenect2's device clock: 0.125 ms per tick, so 30 Hz frames are 266-267 ticks apart.
  EXPECT_EQ(kDeviceTickNs, 125 * kNsPerUs);
  EXPECT_EQ((kNsPerS / 30) / kDeviceTickNs, 266);
  // The Kinect SDK's state values (fixed: they travel in files and on the wire).
  EXPECT_EQ(static_cast<int>(TrackingState::kNotTracked), 0);
  EXPECT_EQ(static_cast<int>(TrackingState::kInferred), 1);
  EXPECT_EQ(static_cast<int>(TrackingState::kTracked), 2);
  const TrackedJoint joint;
  EXPECT_EQ(joint.state, TrackingState::kNotTracked);
  const SensorFrame frame;
  EXPECT_TRUE(frame.joints.empty());
  EXPECT_TRUE(frame.depth.depth_mm.empty());
}

TEST(CameraIntrinsicsTest, DefaultsAreTheKinectV2FactoryCalibration) {
  // 512 x 424, fx = fy = 365.456 px: 2 atan(256 / 365.456) = 70.0 deg horizontally (to the
  // image's outer edges, from the principal point 254.878).
  const CameraIntrinsics k;
  EXPECT_EQ(k.width_px, 512);
  EXPECT_EQ(k.height_px, 424);
  EXPECT_EQ(k.fx_px, 365.456);
  EXPECT_EQ(k.fy_px, 365.456);
  EXPECT_EQ(k.cx_px, 254.878);
  EXPECT_EQ(k.cy_px, 205.395);
}

}  // namespace
}  // namespace trigait::core
