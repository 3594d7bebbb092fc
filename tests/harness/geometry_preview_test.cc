#include "harness/geometry_preview.h"

#include <gtest/gtest.h>

#include <string>

#include "harness/simulation_run.h"

namespace trigait::harness {
namespace {

Scenario Shipped(const std::string& name, double duration_s) {
  Scenario scenario = LoadScenario(std::string(TRIGAIT_SOURCE_DIR) + "/scenarios/" + name);
  scenario.duration_s = duration_s;
  return scenario;
}

// paper_walk's tilted rig sees every joint from all three sensors nearly always, at least
// 1.2 m below the plane; the level rig has the hips 0.4 m below it, with an error gain of ~7.
TEST(GeometryPreviewTest, TiltedAndLevelRigs) {
  const Scenario tilted = Shipped("paper_walk.yaml", 20.0);
  const auto tilted_world = BuildWorld(tilted);
  const GeometryPreview a = PreviewGeometry(tilted, *tilted_world);
  EXPECT_EQ(a.samples, 201);
  ASSERT_EQ(a.points.size(), 6u);
  ASSERT_EQ(a.sensor_names.size(), 3u);
  for (const PointPreview& point : a.points) {
    EXPECT_GE(point.in_view_of_all_three_pct, 98.0) << core::JointName(point.joint);
    EXPECT_GE(point.plane_distance_min_m, 1.2) << core::JointName(point.joint);
    EXPECT_LE(point.plane_distance_max_m, 2.2) << core::JointName(point.joint);
    EXPECT_LT(point.mean_error_gain, 3.0) << core::JointName(point.joint);
  }

  const Scenario level = Shipped("paper_walk_level.yaml", 20.0);
  const auto level_world = BuildWorld(level);
  const GeometryPreview b = PreviewGeometry(level, *level_world);
  ASSERT_EQ(b.points.size(), 6u);
  const PointPreview& hip = b.points[0];
  ASSERT_EQ(hip.joint, core::JointId::kHipLeft);
  EXPECT_GT(hip.plane_distance_min_m, 0.35);
  EXPECT_LT(hip.plane_distance_max_m, 0.5);
  EXPECT_GT(hip.mean_error_gain, 6.0);
  const std::string table = GeometryPreviewTable(b);
  EXPECT_NE(table.find("hip_left"), std::string::npos) << table;
  EXPECT_NE(table.find("k3"), std::string::npos) << table;
  // The JSON form carries the same figures, by joint and sensor.
  const nlohmann::json json = GeometryPreviewJson(b);
  EXPECT_EQ(json["samples"].get<int>(), 201);
  const nlohmann::json& hip_json = json["points"]["hip_left"];
  EXPECT_NEAR(hip_json["plane_distance_min_m"].get<double>(), hip.plane_distance_min_m, 5e-4);
  EXPECT_NEAR(hip_json["error_gain"].get<double>(), hip.mean_error_gain, 5e-3);
  EXPECT_NEAR(hip_json["in_view_pct"]["k2"].get<double>(), hip.in_view_pct[1], 5e-3);
  EXPECT_EQ(json["points"].size(), 6u);
}

// A sensor turned away from the scene sees nothing, so nothing is in view of all three; the
// preview looks from the true pose, so a mounting error that turns it back makes it see again.
TEST(GeometryPreviewTest, ASensorTurnedAwaySeesNothing) {
  Scenario scenario = Shipped("paper_walk.yaml", 5.0);
  scenario.sensors[2].placement.yaw_deg += 180.0;
  const auto world = BuildWorld(scenario);
  const GeometryPreview preview = PreviewGeometry(scenario, *world);
  ASSERT_EQ(preview.points.size(), 6u);  // every joint is checked below
  for (const PointPreview& point : preview.points) {
    EXPECT_EQ(point.in_view_pct[2], 0.0);
    EXPECT_GT(point.in_view_pct[0], 90.0);
    EXPECT_EQ(point.in_view_of_all_three_pct, 0.0);
    // k1 and k2 still see it: multiview's two views.
    EXPECT_GT(point.in_view_of_two_pct, 90.0);
  }
  const std::string table = GeometryPreviewTable(preview);
  EXPECT_NE(table.find("warning: hip_left is in view of all three sensors in only 0.0 %"),
            std::string::npos)
      << table;
  EXPECT_EQ(GeometryPreviewTable(PreviewGeometry(Shipped("paper_walk.yaml", 5.0), *world))
                .find("warning"),
            std::string::npos);
  // The mounting error turns it back: the real sensor sees again.
  scenario.sensors[2].mounting_error.yaw_deg = -45.0;
  scenario.sensors[2].placement.yaw_deg -= 135.0;
  const GeometryPreview turned_back = PreviewGeometry(scenario, *world);
  ASSERT_EQ(turned_back.points.size(), 6u);
  EXPECT_GT(turned_back.points[0].in_view_pct[2], 90.0);
}

// Points on the other side of the plane than the scenario says: negative distances, a warning.
TEST(GeometryPreviewTest, TheWrongSideOfThePlaneIsNamed) {
  Scenario scenario = Shipped("paper_walk.yaml", 2.0);
  scenario.point_side = rig::PointSide::kAbovePlane;
  const auto world = BuildWorld(scenario);
  const GeometryPreview preview = PreviewGeometry(scenario, *world);
  ASSERT_EQ(preview.points.size(), 6u);
  ASSERT_EQ(preview.points[0].joint, core::JointId::kHipLeft);
  EXPECT_LT(preview.points[0].plane_distance_max_m, -1.2);
  const std::string table = GeometryPreviewTable(preview);
  EXPECT_NE(table.find("warning: hip_left reaches 1.30 m onto the other side"), std::string::npos)
      << table;
}

}  // namespace
}  // namespace trigait::harness
