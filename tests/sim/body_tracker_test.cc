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
core::SensorPlacement Sensor() {
  core::SensorPlacement sensor;
  sensor.name = std::string("t");  // not = "t": GCC 12 -O3 false -Wrestrict (GCC bug 105329)
  sensor.yaw_deg = 90.0;
  sensor.intrinsics = core::CameraIntrinsics::Pinhole();  // the tracker's cells, lens aside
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

// The image spans 70.0 x 60.2 deg for the default intrinsics without the lens (SENSOR_MODEL.md):
// the half-angles to the outer pixel edges are atan((cx + 0.5) / fx), atan((W - 0.5 - cx) / fx),
// and so on.
TEST(BodyTrackerTest, FieldOfViewCorners) {
  const core::CameraIntrinsics k = core::CameraIntrinsics::Pinhole();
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
  core::SensorPlacement sensor;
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

// Boundaries, on a camera where every projection is exact in binary: a sensor at the origin
// looking along +x (yaw 0: p_C = (-y_W, -z_W, x_W) exactly), a 16 x 16 pinhole image with fx = fy = 64
// and the principal point on pixel (7, 7). A point at depth z (a power of two) and pixel
// (u, v) with few binary digits projects back onto exactly (u, v).
core::SensorPlacement ExactSensor() {
  core::SensorPlacement sensor;
  sensor.name = "exact";
  sensor.yaw_deg = 0.0;
  sensor.intrinsics = core::CameraIntrinsics::Pinhole();
  sensor.intrinsics.width_px = 16;
  sensor.intrinsics.height_px = 16;
  sensor.intrinsics.fx_px = 64.0;
  sensor.intrinsics.fy_px = 64.0;
  sensor.intrinsics.cx_px = 7.0;
  sensor.intrinsics.cy_px = 7.0;
  return sensor;
}

// The world point ExactSensor() sees at pixel (u, v), depth z.
core::Vec3 AtPixel(double u_px, double v_px, double z_m) {
  const double x_C = (u_px - 7.0) * z_m / 64.0;
  const double y_C = (v_px - 7.0) * z_m / 64.0;
  return {z_m, -x_C, -y_C};
}

// The tracked joint of `p_W`, with an anchor joint in the image centre so that the result is
// never the empty "no body" vector.
core::TrackedJoint TrackOne(const core::Vec3& p_W, const TrackerConfig& config,
                            const std::vector<float>& depth = {}) {
  const auto joints =
      TrackPoints({{JointId::kKneeLeft, p_W}, {JointId::kHipLeft, AtPixel(7.0, 7.0, 2.0)}},
                  ExactSensor(), depth, config);
  EXPECT_EQ(joints.size(), 2u);
  return joints.empty() ? core::TrackedJoint{} : joints[0];
}

TEST(BodyTrackerTest, ExactCameraProjectsExactly) {
  const core::TrackedJoint joint = TrackOne(AtPixel(3.25, 12.5, 2.0), Ideal());
  EXPECT_EQ(joint.state, TrackingState::kTracked);
  EXPECT_EQ(joint.u_px, 3.25);
  EXPECT_EQ(joint.v_px, 12.5);
  EXPECT_EQ(joint.p_CJ_m.z, 2.0);
}

TEST(BodyTrackerTest, RangeBoundariesAreInclusive) {
  // min_range_m = 0.5, max_range_m = 4.5: both ends are in range, one ulp beyond is not.
  const TrackerConfig config = Ideal();
  const auto state_at = [&](double z) { return TrackOne(AtPixel(7.0, 7.0, z), config).state; };
  EXPECT_EQ(state_at(0.5), TrackingState::kTracked);
  EXPECT_EQ(state_at(std::nextafter(0.5, 1.0)), TrackingState::kTracked);
  EXPECT_EQ(state_at(std::nextafter(0.5, 0.0)), TrackingState::kNotTracked);
  EXPECT_EQ(state_at(4.5), TrackingState::kTracked);
  EXPECT_EQ(state_at(std::nextafter(4.5, 0.0)), TrackingState::kTracked);
  EXPECT_EQ(state_at(std::nextafter(4.5, 5.0)), TrackingState::kNotTracked);
  // The same in occlusion mode (with nothing in front).
  const std::vector<float> empty(16 * 16, 0.0f);
  EXPECT_EQ(TrackOne(AtPixel(7.0, 7.0, 0.5), TrackerConfig{}, empty).state,
            TrackingState::kTracked);
  EXPECT_EQ(TrackOne(AtPixel(7.0, 7.0, std::nextafter(4.5, 5.0)), TrackerConfig{}, empty).state,
            TrackingState::kNotTracked);
  // A configured range moves the ends with it.
  TrackerConfig narrow = Ideal();
  narrow.min_range_m = 1.0;
  narrow.max_range_m = 2.0;
  EXPECT_EQ(TrackOne(AtPixel(7.0, 7.0, 1.0), narrow).state, TrackingState::kTracked);
  EXPECT_EQ(TrackOne(AtPixel(7.0, 7.0, std::nextafter(1.0, 0.0)), narrow).state,
            TrackingState::kNotTracked);
  EXPECT_EQ(TrackOne(AtPixel(7.0, 7.0, 2.0), narrow).state, TrackingState::kTracked);
  EXPECT_EQ(TrackOne(AtPixel(7.0, 7.0, std::nextafter(2.0, 3.0)), narrow).state,
            TrackingState::kNotTracked);
}

TEST(BodyTrackerTest, ImageBoundariesFollowThePixelCells) {
  // Pixel (u, v) covers [u - 0.5, u + 0.5) x [v - 0.5, v + 0.5): the image is
  // [-0.5, 15.5) x [-0.5, 15.5).
  const auto state_at = [](double u, double v) {
    return TrackOne(AtPixel(u, v, 2.0), Ideal()).state;
  };
  const double below_half = 15.5 - 1.0 / 1024.0;  // 15.4990234375, exact
  // The last column and row, their centres and just inside their outer edges.
  EXPECT_EQ(state_at(15.0, 7.0), TrackingState::kTracked);
  EXPECT_EQ(state_at(below_half, 7.0), TrackingState::kTracked);
  EXPECT_EQ(state_at(7.0, 15.0), TrackingState::kTracked);
  EXPECT_EQ(state_at(7.0, below_half), TrackingState::kTracked);
  EXPECT_EQ(state_at(below_half, below_half), TrackingState::kTracked);
  // On and beyond the outer edges.
  EXPECT_EQ(state_at(15.5, 7.0), TrackingState::kNotTracked);
  EXPECT_EQ(state_at(7.0, 15.5), TrackingState::kNotTracked);
  EXPECT_EQ(state_at(16.0, 7.0), TrackingState::kNotTracked);
  // The first column and row: -0.5 is inside (pixel 0's edge), just below it is not.
  EXPECT_EQ(state_at(0.0, 0.0), TrackingState::kTracked);
  EXPECT_EQ(state_at(-0.5, 7.0), TrackingState::kTracked);
  EXPECT_EQ(state_at(7.0, -0.5), TrackingState::kTracked);
  EXPECT_EQ(state_at(-0.5 - 1.0 / 1024.0, 7.0), TrackingState::kNotTracked);
  EXPECT_EQ(state_at(7.0, -0.5 - 1.0 / 1024.0), TrackingState::kNotTracked);
  // Nothing in view at all: no body.
  EXPECT_TRUE(
      TrackPoints({{JointId::kKneeLeft, AtPixel(15.5, 7.0, 2.0)}}, ExactSensor(), {}, Ideal())
          .empty());
}

// The occlusion test reads the pixel the joint falls in: an occluder there (and only there)
// makes it Inferred.
TrackingState StateWithOccluderAt(double u, double v, int occluder_u, int occluder_v) {
  std::vector<float> depth(16 * 16, 0.0f);
  depth[static_cast<std::size_t>(occluder_v * 16 + occluder_u)] = 1.0f;  // 1 m before the joint
  return TrackOne(AtPixel(u, v, 2.0), TrackerConfig{}, depth).state;
}

TEST(BodyTrackerTest, OcclusionReadsThePixelCellTheJointIsIn) {
  // Interior cells: [u - 0.5, u + 0.5) belongs to pixel u.
  EXPECT_EQ(StateWithOccluderAt(3.0, 4.0, 3, 4), TrackingState::kInferred);
  EXPECT_EQ(StateWithOccluderAt(3.4375, 4.0, 3, 4), TrackingState::kInferred);
  EXPECT_EQ(StateWithOccluderAt(3.5, 4.0, 4, 4), TrackingState::kInferred);
  EXPECT_EQ(StateWithOccluderAt(3.5, 4.0, 3, 4), TrackingState::kTracked);
  EXPECT_EQ(StateWithOccluderAt(3.0, 4.5, 3, 5), TrackingState::kInferred);
  // The last column and row, up to their outer edges.
  const double below_half = 15.5 - 1.0 / 1024.0;
  EXPECT_EQ(StateWithOccluderAt(below_half, 7.0, 15, 7), TrackingState::kInferred);
  EXPECT_EQ(StateWithOccluderAt(7.0, below_half, 7, 15), TrackingState::kInferred);
  EXPECT_EQ(StateWithOccluderAt(below_half, below_half, 15, 15), TrackingState::kInferred);
  // The first column and row, inside their outer edges.
  EXPECT_EQ(StateWithOccluderAt(-0.4375, 7.0, 0, 7), TrackingState::kInferred);
  EXPECT_EQ(StateWithOccluderAt(7.0, -0.4375, 7, 0), TrackingState::kInferred);
}

// A joint exactly on the image's left or top edge (u_px or v_px = -0.5) is in pixel 0's cell
// [-0.5, 0.5) and its occlusion test reads pixel 0. (It used to take the pixel with
// std::lround, which rounds -0.5 to -1: it read the previous row's last pixel, here (15, 6),
// and for v_px = -0.5 an index outside the image.)
TEST(BodyTrackerTest, JointOnTheLeftOrTopEdgeReadsPixelZero) {
  EXPECT_EQ(StateWithOccluderAt(-0.5, 7.0, 0, 7), TrackingState::kInferred);
  EXPECT_EQ(StateWithOccluderAt(-0.5, 7.0, 15, 6), TrackingState::kTracked);
  EXPECT_EQ(StateWithOccluderAt(7.0, -0.5, 7, 0), TrackingState::kInferred);
  EXPECT_EQ(StateWithOccluderAt(-0.5, -0.5, 0, 0), TrackingState::kInferred);
}

TEST(BodyTrackerTest, InferredOnlyBeyondTheMargin) {
  // Joint at 2 m, margin 0.25 m: a surface at exactly 1.75 m (exact in float) is within the
  // margin (Tracked), one float nearer is not (Inferred).
  TrackerConfig config;
  config.occlusion_margin_m = 0.25;
  std::vector<float> depth(16 * 16, 0.0f);
  const auto state_with_surface = [&](float surface_m) {
    depth[7 * 16 + 3] = surface_m;
    return TrackOne(AtPixel(3.0, 7.0, 2.0), config, depth).state;
  };
  EXPECT_EQ(state_with_surface(1.75f), TrackingState::kTracked);
  EXPECT_EQ(state_with_surface(std::nextafter(1.75f, 0.0f)), TrackingState::kInferred);
  EXPECT_EQ(state_with_surface(2.5f), TrackingState::kTracked);  // behind the joint
}

// The tracker's configuration problems, as the scenario loader reports them.
TEST(BodyTrackerTest, ConfigProblemsNameTheField) {
  TrackerConfig config;
  EXPECT_TRUE(config.Problems().empty());
  config.occlusion_margin_m = 5.0;  // the bound
  EXPECT_TRUE(config.Problems().empty());
  config.occlusion_margin_m = -0.01;
  config.max_range_m = 0.4;  // below min_range_m = 0.5
  ASSERT_EQ(config.Problems().size(), 2u);
  EXPECT_EQ(config.Problems()[0].field, "occlusion_margin_m");
  EXPECT_EQ(config.Problems()[1].field, "max_range_m");
  EXPECT_EQ(config.Problems()[1].message, "must be larger than min_range_m");
  EXPECT_THROW(TrackPoints({}, Sensor(), {}, config), std::invalid_argument);
}

}  // namespace
}  // namespace trigait::sim
