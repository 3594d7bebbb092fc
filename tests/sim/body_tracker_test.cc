#include "sim/body_tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sim/depth_renderer.h"
#include "sim/world.h"

namespace trigait::sim {
namespace {

using core::JointId;
using core::TrackingState;
constexpr double kDeg = std::numbers::pi / 180.0;

// A sensor at the origin looking along +y: camera x = world x, camera y = -world z, z = world y.
rig::SensorPlacement Sensor() {
  rig::SensorPlacement sensor;
  sensor.name = "t";
  sensor.yaw_deg = 90.0;
  return sensor;
}

TrackerConfig Ideal() {
  TrackerConfig config;
  config.mode = TrackerConfig::Mode::kIdeal;
  return config;
}

TrackingState StateOf(const core::Vec3& p_W, const TrackerConfig& config,
                      const std::vector<float>& depth = {}) {
  const auto joints = TrackPoints({{JointId::kKneeLeft, p_W}}, Sensor(), depth, config);
  return joints.empty() ? TrackingState::kNotTracked : joints[0].state;
}

TEST(BodyTrackerTest, ProjectsLikeThePinhole) {
  const auto joints = TrackPoints({{JointId::kHipLeft, {0.3, 2.0, -0.4}}}, Sensor(), {}, Ideal());
  ASSERT_EQ(joints.size(), 1u);
  EXPECT_EQ(joints[0].state, TrackingState::kTracked);
  EXPECT_NEAR(joints[0].p_CJ_m.x, 0.3, 1e-12);
  EXPECT_NEAR(joints[0].p_CJ_m.y, 0.4, 1e-12);
  EXPECT_NEAR(joints[0].p_CJ_m.z, 2.0, 1e-12);
  EXPECT_NEAR(joints[0].u_px, 365.456 * 0.15 + 254.878, 1e-9);
  EXPECT_NEAR(joints[0].v_px, 365.456 * 0.2 + 205.395, 1e-9);
}

// The image spans 70.0 x 60.2 deg for the default intrinsics (SENSOR_MODEL.md): the half-angles
// to the outer pixel edges are atan((cx + 0.5) / fx), atan((W - 0.5 - cx) / fx), and so on.
TEST(BodyTrackerTest, FieldOfViewCorners) {
  const core::CameraIntrinsics k;
  const double left = std::atan((k.cx_px + 0.5) / k.fx_px);
  const double right = std::atan((k.width_px - 0.5 - k.cx_px) / k.fx_px);
  const double top = std::atan((k.cy_px + 0.5) / k.fy_px);
  const double bottom = std::atan((k.height_px - 0.5 - k.cy_px) / k.fy_px);
  EXPECT_NEAR((left + right) / kDeg, 70.0, 0.05);
  EXPECT_NEAR((top + bottom) / kDeg, 60.2, 0.05);
  // Points just inside / outside each edge at 2 m.
  const double eps = 0.02 * kDeg;
  auto at = [](double horizontal, double vertical) {
    return core::Vec3{2.0 * std::tan(horizontal), 2.0, -2.0 * std::tan(vertical)};
  };
  EXPECT_EQ(StateOf(at(right - eps, bottom - eps), Ideal()), TrackingState::kTracked);
  EXPECT_EQ(StateOf(at(-(left - eps), -(top - eps)), Ideal()), TrackingState::kTracked);
  EXPECT_EQ(StateOf(at(right + eps, 0), Ideal()), TrackingState::kNotTracked);
  EXPECT_EQ(StateOf(at(-(left + eps), 0), Ideal()), TrackingState::kNotTracked);
  EXPECT_EQ(StateOf(at(0, bottom + eps), Ideal()), TrackingState::kNotTracked);
  EXPECT_EQ(StateOf(at(0, -(top + eps)), Ideal()), TrackingState::kNotTracked);
}

TEST(BodyTrackerTest, OutOfRangeIsNotTracked) {
  EXPECT_EQ(StateOf({0, 0.45, 0}, Ideal()), TrackingState::kNotTracked);
  EXPECT_EQ(StateOf({0, 4.6, 0}, Ideal()), TrackingState::kNotTracked);
  EXPECT_EQ(StateOf({0, -2.0, 0}, Ideal()), TrackingState::kNotTracked);  // behind
  EXPECT_EQ(StateOf({0, 4.4, 0}, Ideal()), TrackingState::kTracked);
  // No point in view: no body.
  EXPECT_TRUE(TrackPoints({{JointId::kHipLeft, {0, 9, 0}}}, Sensor(), {}, Ideal()).empty());
}

TEST(BodyTrackerTest, OccludedJointIsInferred) {
  const core::Vec3 p{0.0, 3.0, 0.0};                  // at the principal point's pixel (255, 205)
  std::vector<float> depth(512 * 424, 3.0f - 0.08f);  // its own surface, a limb radius nearer
  TrackerConfig config;
  EXPECT_EQ(StateOf(p, config, depth), TrackingState::kTracked);
  depth[205 * 512 + 255] = 2.0f;  // something 1 m in front
  EXPECT_EQ(StateOf(p, config, depth), TrackingState::kInferred);
  EXPECT_EQ(StateOf(p, Ideal(), depth), TrackingState::kTracked);
  depth[205 * 512 + 255] = 0.0f;  // no return there: not evidence of an occluder
  EXPECT_EQ(StateOf(p, config, depth), TrackingState::kTracked);
  EXPECT_THROW(StateOf(p, config, std::vector<float>(10, 1.0f)), std::invalid_argument);
}

// Rendered: a sensor beside the walking line sees the far hip through the pelvis -> Inferred,
// the near hip mostly Tracked.
TEST(BodyTrackerTest, FarHipInSideViewIsInferred) {
  World world(SceneConfig{});
  DepthRenderer renderer(world, 512, 424);
  rig::SensorPlacement sensor;
  sensor.p_WC_m = {-2.0, 4.055, 0.9};
  sensor.yaw_deg = 0.0;  // looking along +x, at the line x = 0.915
  std::vector<float> depth;
  int far_inferred = 0, samples = 0;
  for (core::TimeNs t = 0; t < 3 * core::kNsPerS; t += 100 * core::kNsPerMs) {
    world.SetTime(t);
    const auto& path = world.walk()->PathAt(core::NsToSeconds(t));
    if (path.turning) continue;
    renderer.Render(world, sensor, depth);
    std::vector<TruePoint> points;
    for (JointId j : {JointId::kHipLeft, JointId::kHipRight})
      points.push_back({j, world.TruePoint(j)});
    const auto joints = TrackPoints(points, sensor, depth, TrackerConfig{});
    ASSERT_EQ(joints.size(), 2u);
    const int far = joints[0].p_CJ_m.z > joints[1].p_CJ_m.z ? 0 : 1;
    if (joints[static_cast<std::size_t>(far)].state == TrackingState::kInferred) ++far_inferred;
    ++samples;
  }
  ASSERT_GT(samples, 10);
  EXPECT_GT(far_inferred, samples * 9 / 10);
}

}  // namespace
}  // namespace trigait::sim
