#include "sim/depth_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace trigait::sim {
namespace {

World* BoardWorld() {
  static World* world = [] {
    SceneConfig config;
    config.kind = SceneConfig::Kind::kStaticBoard;
    return new World(config);
  }();
  return world;
}

float At(const std::vector<float>& depth, int u, int v) {
  return depth[static_cast<std::size_t>(v) * 512 + static_cast<std::size_t>(u)];
}

core::SensorPlacement FacingBoard(double height_m) {
  core::SensorPlacement sensor;
  sensor.name = "test";
  sensor.p_WC_m = {0.915, 0.0, height_m};
  sensor.yaw_deg = 90.0;  // optical axis +y
  return sensor;
}

// The board's near face (centre y = 4.055, thickness 0.01) is 4.050 m along the optical axis;
// pixels project by u = fx x / z + cx, v = fy y / z + cy (y down).
TEST(DepthRendererTest, BoardDepthAndPixelGeometry) {
  World& world = *BoardWorld();
  DepthRenderer renderer(world, 512, 424);
  std::vector<float> depth;
  // Camera 0.2 m above the board's centre: the centre appears 0.2 fy / 4.05 = 18 px below cy.
  renderer.Render(world, FacingBoard(0.61), depth);
  ASSERT_EQ(depth.size(), 512u * 424u);
  const double fy = 365.456, cy = 205.395, cx = 254.878;
  const int u0 = static_cast<int>(std::lround(cx));
  const int v_centre = static_cast<int>(std::lround(cy + fy * 0.2 / 4.05));
  EXPECT_NEAR(At(depth, u0, v_centre), 4.05, 0.001);
  // The board's top edge (z = 0.71) is 0.1 m above the camera: v = cy - 9.0.
  const double v_top = cy - fy * 0.1 / 4.05;
  EXPECT_NEAR(At(depth, u0, static_cast<int>(std::ceil(v_top + 0.5))), 4.05, 0.001);
  EXPECT_EQ(At(depth, u0, static_cast<int>(std::floor(v_top - 0.5))), 0.0f);  // sky: no return
  // Its side edges at x = +/-0.3 m: u = cx +/- 27.1.
  const double du = 365.456 * 0.3 / 4.05;
  EXPECT_NEAR(At(depth, static_cast<int>(std::ceil(cx + du - 1)), v_centre), 4.05, 0.001);
  EXPECT_GT(std::abs(At(depth, static_cast<int>(std::floor(cx + du + 1)), v_centre) - 4.05), 0.1);
  EXPECT_EQ(renderer.renders(), 1u);
  EXPECT_TRUE(renderer.reads_depth_directly());
}

// The floor seen from 1 m height: the bottom row's ray y_C / z_C = (423 - cy) / fy hits z = 0 at
// z_C = 1 / ((423 - cy) / fy).
TEST(DepthRendererTest, FloorDepthIsExact) {
  World& world = *BoardWorld();
  DepthRenderer renderer(world, 512, 424);
  std::vector<float> depth;
  core::SensorPlacement sensor = FacingBoard(1.0);
  sensor.yaw_deg = -90.0;  // away from the board
  renderer.Render(world, sensor, depth);
  for (int v : {300, 380, 423}) {
    const double expected = 1.0 / ((v - 205.395) / 365.456);
    EXPECT_NEAR(At(depth, 100, v), expected, 2e-4 * expected * expected) << "row " << v;
  }
  EXPECT_EQ(At(depth, 100, 100), 0.0f);  // above the horizon
}

// The board is visible from both faces.
TEST(DepthRendererTest, BoardVisibleFromBehind) {
  World& world = *BoardWorld();
  DepthRenderer renderer(world, 512, 424);
  std::vector<float> depth;
  core::SensorPlacement sensor = FacingBoard(0.41);
  sensor.p_WC_m.y = 8.0;
  sensor.yaw_deg = -90.0;
  renderer.Render(world, sensor, depth);
  EXPECT_NEAR(At(depth, 255, 205), 8.0 - 4.06, 0.001);
}

TEST(DepthRendererTest, RejectsBadSizes) {
  World& world = *BoardWorld();
  EXPECT_THROW(DepthRenderer(world, 0, 424), std::invalid_argument);
  DepthRenderer renderer(world, 64, 48);
  std::vector<float> depth;
  EXPECT_THROW(renderer.Render(world, FacingBoard(1.0), depth), std::invalid_argument);
}

// The mannequin walking toward a frontal camera: its nearest surface at the pelvis pixel lies
// in front of the hip joint centres by roughly a body half-depth, never behind them.
TEST(DepthRendererTest, MannequinSurfaceIsInFrontOfItsJoints) {
  World world(SceneConfig{});
  DepthRenderer renderer(world, 512, 424);
  std::vector<float> depth;
  core::SensorPlacement sensor;
  sensor.p_WC_m = {0.915, 0.0, 0.8};
  sensor.yaw_deg = 90.0;
  world.SetTime(core::kNsPerS);
  renderer.Render(world, sensor, depth);
  const core::Vec3 knee = core::WorldToCamera(sensor, world.TruePoint(core::JointId::kKneeLeft));
  const int u = static_cast<int>(std::lround(365.456 * knee.x / knee.z + 254.878));
  const int v = static_cast<int>(std::lround(365.456 * knee.y / knee.z + 205.395));
  const double surface = At(depth, u, v);
  EXPECT_LT(surface, knee.z - 0.02);
  EXPECT_GT(surface, knee.z - 0.15);
}

// A region renders exactly the whole image's pixels there (the scissor masks, it does not move
// a triangle) and leaves every other pixel as it was; a region off the image renders nothing.
TEST(DepthRendererTest, ARegionGetsTheWholeImagesPixelsAndNothingElse) {
  World world(SceneConfig{});
  DepthRenderer renderer(world, 512, 424);
  core::SensorPlacement sensor;
  sensor.p_WC_m = {0.0, 0.0, 2.2};
  sensor.yaw_deg = 48.0;
  sensor.pitch_deg = -28.0;
  world.SetTime(3 * core::kNsPerS);
  std::vector<float> whole;
  renderer.Render(world, sensor, whole);
  for (const core::PixelRect region :
       {core::PixelRect{200, 150, 330, 400}, core::PixelRect{-20, 380, 40, 430},
        core::PixelRect{500, 410, 600, 500}}) {
    std::vector<float> part(whole.size(), -1.0f);
    renderer.Render(world, sensor, part, region);
    int inside = 0, with_depth = 0;
    for (int v = 0; v < 424; ++v) {
      for (int u = 0; u < 512; ++u) {
        if (region.Contains(u, v)) {
          ASSERT_EQ(At(part, u, v), At(whole, u, v)) << u << "," << v;
          ++inside;
          with_depth += At(part, u, v) > 0.0f;
        } else {
          ASSERT_EQ(At(part, u, v), -1.0f) << u << "," << v;
        }
      }
    }
    EXPECT_GT(inside, 100);
    EXPECT_GT(with_depth, 100);  // the floor and the body, not an empty buffer
  }
  std::vector<float> untouched(whole.size(), -1.0f);
  renderer.Render(world, sensor, untouched, core::PixelRect{600, 0, 700, 10});
  EXPECT_EQ(untouched, std::vector<float>(whole.size(), -1.0f));
  // The whole image again after a region: the same as the first time.
  std::vector<float> again;
  renderer.Render(world, sensor, again);
  EXPECT_EQ(again, whole);
}

}  // namespace
}  // namespace trigait::sim
