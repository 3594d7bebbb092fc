#include "rig/rig_geometry.h"

#include <gtest/gtest.h>

#include <cmath>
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
  for (const core::SensorPlacement& s : g.sensors) {
    const core::Vec3 p{1.2, 2.3, 0.4};
    EXPECT_NEAR((core::CameraToWorld(s, core::WorldToCamera(s, p)) - p).Norm(), 0.0, 1e-12);
    EXPECT_GT(core::WorldToCamera(s, p).z, 0.0) << s.name << " sees the walking area";
  }
}

}  // namespace
}  // namespace trigait::rig
