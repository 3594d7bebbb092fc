#include "harness/scenario.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace trigait::harness {
namespace {

// A minimal valid rig, to which each test appends what it checks.
const char kRig[] = R"(rig:
  sensors:
    - {name: k1, position_m: [0, 0, 1.35], yaw_deg: 43.73}
    - {name: k2, position_m: [4.6, 0, 1.35], yaw_deg: 136.27}
    - {name: k3, position_m: [2.3, 4.6, 1.35], yaw_deg: 270}
)";

std::string ErrorOf(const std::string& text) {
  try {
    ParseScenario(text, "test.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(ScenarioTest, DefaultsWhenOnlyTheRigIsGiven) {
  const Scenario scenario = ParseScenario(kRig, "test.yaml");
  ASSERT_EQ(scenario.sensors.size(), 3u);
  EXPECT_EQ(scenario.sensors[2].placement.name, "k3");
  EXPECT_DOUBLE_EQ(scenario.sensors[1].placement.p_WC_m.x, 4.6);
  EXPECT_DOUBLE_EQ(scenario.schedule.slot_ms, 15.0);
  EXPECT_EQ(scenario.point_side, rig::PointSide::kBelowPlane);
  EXPECT_TRUE(scenario.sensors[0].frame_phase_from_seed);
  EXPECT_EQ(scenario.seed, 1u);
}

TEST(ScenarioTest, ReadsNestedValues) {
  const std::string text = std::string("seed: 42\nduration_s: 3.5\n") + kRig +
                           "  point_side: above\n"
                           "network:\n  link: {delay_ms_mean: 1.5, loss_pct: 2}\n"
                           "measurement: {depth_source: tracker_joint, patch_px: 10}\n"
                           "scene: {kind: static_board, board: {center_m: [1, 2, 3]}}\n"
                           "checks:\n  - {metric: fused.min, min: 10}\n";
  const Scenario scenario = ParseScenario(text, "test.yaml");
  EXPECT_EQ(scenario.seed, 42u);
  EXPECT_DOUBLE_EQ(scenario.duration_s, 3.5);
  EXPECT_EQ(scenario.point_side, rig::PointSide::kAbovePlane);
  EXPECT_DOUBLE_EQ(scenario.link.delay_ms_mean, 1.5);
  EXPECT_DOUBLE_EQ(scenario.link.loss_pct, 2.0);
  EXPECT_EQ(scenario.measurement.depth_source, rig::MeasurementConfig::DepthSource::kTrackerJoint);
  EXPECT_EQ(scenario.measurement.patch_px, 10);
  EXPECT_EQ(scenario.scene.kind, sim::SceneConfig::Kind::kStaticBoard);
  EXPECT_DOUBLE_EQ(scenario.scene.board.p_W_center_m.z, 3.0);
  ASSERT_EQ(scenario.checks.size(), 1u);
  EXPECT_EQ(scenario.checks[0].name, "fused.min");
  EXPECT_EQ(scenario.checks[0].line, 14);
}

// Tilt and a mounting error: the calibration is what the scenario says, the simulated sensor
// sits at the calibration plus the error.
TEST(ScenarioTest, TiltAndMountingError) {
  const Scenario scenario = ParseScenario(
      "rig:\n  sensors:\n"
      "    - {name: k1, position_m: [0, 0, 2.2], yaw_deg: 43, pitch_deg: -20, roll_deg: 1.5,\n"
      "       mounting_error: {position_m: [0.01, -0.02, 0.03], yaw_deg: 0.5, pitch_deg: -1}}\n"
      "    - {name: k2, position_m: [4.6, 0, 2.2], yaw_deg: 137, pitch_deg: -20}\n"
      "    - {name: k3, position_m: [2.3, 4.6, 2.2], yaw_deg: 270, pitch_deg: -20}\n",
      "test.yaml");
  const SensorSetup& k1 = scenario.sensors[0];
  EXPECT_DOUBLE_EQ(k1.placement.pitch_deg, -20.0);
  EXPECT_DOUBLE_EQ(k1.placement.roll_deg, 1.5);
  const core::SensorPlacement real = k1.TruePlacement();
  EXPECT_DOUBLE_EQ(real.p_WC_m.x, 0.01);
  EXPECT_DOUBLE_EQ(real.p_WC_m.z, 2.23);
  EXPECT_DOUBLE_EQ(real.yaw_deg, 43.5);
  EXPECT_DOUBLE_EQ(real.pitch_deg, -21.0);
  EXPECT_DOUBLE_EQ(real.roll_deg, 1.5);
  // The server is given the calibration.
  EXPECT_DOUBLE_EQ(scenario.Geometry().sensors[0].p_WC_m.z, 2.2);
  EXPECT_DOUBLE_EQ(scenario.Geometry().sensors[0].yaw_deg, 43.0);
  // Without an error the real pose is the calibration.
  EXPECT_EQ(scenario.sensors[1].TruePlacement().p_WC_m, scenario.sensors[1].placement.p_WC_m);
  // Out of range, unknown keys.
  EXPECT_NE(ErrorOf("rig:\n  sensors:\n    - {name: k1, position_m: [0, 0, 1], pitch_deg: 95}\n")
                .find("'rig.sensors[0].pitch_deg'"),
            std::string::npos);
  const std::string unknown = ErrorOf(
      "rig:\n  sensors:\n    - {name: k1, position_m: [0, 0, 1], mounting_error: {tilt: 1}}\n");
  EXPECT_NE(unknown.find("'rig.sensors[0].mounting_error.tilt': unknown key"), std::string::npos)
      << unknown;
}

// --set PATH=VALUE: replaces a value, adds a missing one, reaches list entries; what it gives
// is checked like the file, and errors say it came from --set.
TEST(ScenarioTest, OverridesChangeValuesBeforeTheFileIsRead) {
  const auto parse = [](const std::vector<std::string>& overrides) {
    return ParseScenario(kRig, "test.yaml", overrides);
  };
  const Scenario changed =
      parse({"rig.sensors[1].pitch_deg=-20", "seed=7", "network.link.loss_pct=2.5",
             "sensor_model.depth_noise=false", "rig.sensors[2].position_m=[2.3, 4.7, 1.35]"});
  EXPECT_DOUBLE_EQ(changed.sensors[1].placement.pitch_deg, -20.0);
  EXPECT_DOUBLE_EQ(changed.sensors[0].placement.pitch_deg, 0.0);
  EXPECT_EQ(changed.seed, 7u);
  EXPECT_DOUBLE_EQ(changed.link.loss_pct, 2.5);  // added: the file has no network section
  EXPECT_FALSE(changed.depth_noise.enabled);
  EXPECT_DOUBLE_EQ(changed.sensors[2].placement.p_WC_m.y, 4.7);
  // Later overrides win.
  EXPECT_EQ(parse({"seed=7", "seed=9"}).seed, 9u);
  // The index one past a list's end appends: a 4th sensor for a what-if run.
  const Scenario four = parse({"rig.sensors[3]={name: k4, position_m: [-0.4, 3.0, 1.35]}"});
  ASSERT_EQ(four.sensors.size(), 4u);
  EXPECT_EQ(four.sensors[3].placement.name, "k4");
  EXPECT_DOUBLE_EQ(four.sensors[3].placement.p_WC_m.x, -0.4);

  const auto error = [&](const std::vector<std::string>& overrides) {
    try {
      parse(overrides);
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error({"rig.sensors[1].pitch_deg=95"}),
            "test.yaml: 'rig.sensors[1].pitch_deg': must be between -89 and 89, got 95 "
            "(given with --set)");
  EXPECT_NE(error({"rig.sensors[0].pich_deg=1"}).find("unknown key"), std::string::npos);
  EXPECT_NE(error({"rig.sensors[3].pitch_deg=1"}).find("'rig.sensors[3]': no such list entry"),
            std::string::npos);
  EXPECT_NE(error({"rig.sensors[4]={name: k5, position_m: [0, 1, 1.35]}"}).find("[3] appends"),
            std::string::npos);
  EXPECT_NE(error({"seed"}).find("'--set seed': expected PATH=VALUE"), std::string::npos);
  EXPECT_NE(error({"seed=[1"}).find("not valid YAML"), std::string::npos);
  EXPECT_NE(error({"rig..x=1"}).find("empty step"), std::string::npos);
  EXPECT_NE(error({"rig.sensors[x]=1"}).find("list index"), std::string::npos);
  EXPECT_NE(error({"rig.sensors[0].name.x=1"}).find("'rig.sensors[0].name' is not a mapping"),
            std::string::npos);
  // An override that breaks the geometry is the geometry check's error.
  EXPECT_NE(error({"rig.sensors[1].position_m=[4.6, 0, 2]"}).find("horizontal plane"),
            std::string::npos);
}

TEST(ScenarioTest, UnknownKeyNamesLineAndKey) {
  const std::string error = ErrorOf(std::string(kRig) + "schedule: {slot_ms: 15, slots: 4}\n");
  EXPECT_NE(error.find("test.yaml:6:"), std::string::npos) << error;
  EXPECT_NE(error.find("'schedule.slots': unknown key"), std::string::npos) << error;
}

TEST(ScenarioTest, WrongTypeAndRangeAreErrors) {
  EXPECT_NE(
      ErrorOf(std::string("duration_s: soon\n") + kRig).find("'duration_s': expected a number"),
      std::string::npos);
  EXPECT_NE(ErrorOf(std::string("duration_s: -1\n") + kRig).find("must be between"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf(std::string(kRig) + "  point_side: sideways\n").find("must be one of: below, above"),
      std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kRig) + "network: {link: {loss_pct: 150}}\n")
                .find("network.link.loss_pct"),
            std::string::npos);
}

// The scene's values are refused at load, with the line and key, before any world is built
// (`trigait check` previews the geometry from the world; the file's own line is only known here).
TEST(ScenarioTest, BadSceneValuesAreRefusedAtLoad) {
  EXPECT_EQ(ErrorOf(std::string(kRig) + "scene:\n  kind: walk\n  walk: {subject_height_m: 0.5}\n"),
            "test.yaml:8: 'scene.walk.subject_height_m': must be between 1 and 2.5, got 0.5");
  EXPECT_EQ(ErrorOf(std::string(kRig) + "scene:\n  kind: static_board\n  board: {width_m: 0}\n"),
            "test.yaml:8: 'scene.board.width_m': must be between 0.001 and 20, got 0");
}

// sensor_model.tracker_errors: on by default, every effect and size readable, a bad size
// refused at its line with its dotted key; the ideal tracker has none, and refuses them given.
TEST(ScenarioTest, TrackerErrorsAreReadAndCheckedAtTheirKey) {
  EXPECT_TRUE(ParseScenario(kRig, "test.yaml").tracker_errors.enabled);
  EXPECT_FALSE(ParseScenario(std::string(kRig) + "sensor_model:\n  tracker: ideal\n", "test.yaml")
                   .tracker_errors.enabled);
  EXPECT_EQ(ErrorOf(std::string(kRig) +
                    "sensor_model:\n  tracker: ideal\n  tracker_errors: {swaps: false}\n"),
            "test.yaml:8: 'sensor_model.tracker_errors': the ideal tracker (sensor_model.tracker: "
            "ideal) has no errors; remove this section or use tracker: occlusion");
  const Scenario scenario = ParseScenario(
      std::string(kRig) +
          "sensor_model:\n  tracker_errors:\n    swaps: false\n    jitter_rho_per_frame: 0.5\n"
          "    knee: {common_offset_mm: 3, view_offset_mm: 4, jitter_mm_at_2m: 5}\n",
      "test.yaml");
  const sim::TrackerErrorConfig& errors = scenario.tracker_errors;
  EXPECT_TRUE(errors.enabled);
  EXPECT_FALSE(errors.swaps);
  EXPECT_TRUE(errors.jitter);
  EXPECT_DOUBLE_EQ(errors.jitter_rho_per_frame, 0.5);
  EXPECT_DOUBLE_EQ(errors.knee.common_offset_mm, 3.0);
  EXPECT_DOUBLE_EQ(errors.knee.view_offset_mm, 4.0);
  EXPECT_DOUBLE_EQ(errors.knee.jitter_mm_at_2m, 5.0);
  EXPECT_DOUBLE_EQ(errors.hip.jitter_mm_at_2m, sim::TrackerErrorConfig{}.hip.jitter_mm_at_2m);
  EXPECT_FALSE(
      ParseScenario(std::string(kRig) + "sensor_model:\n  tracker_errors: {enabled: false}\n",
                    "test.yaml")
          .tracker_errors.enabled);
  EXPECT_EQ(ErrorOf(std::string(kRig) +
                    "sensor_model:\n  tracker_errors:\n    ankle: {jitter_mm_at_2m: -2}\n"),
            "test.yaml:8: 'sensor_model.tracker_errors.ankle.jitter_mm_at_2m': must be between 0 "
            "and 1000, got -2");
  EXPECT_NE(ErrorOf(std::string(kRig) + "sensor_model:\n  tracker_errors: {jitter_mm: 2}\n")
                .find("'sensor_model.tracker_errors.jitter_mm'"),
            std::string::npos);
}

// sensor_model.flying_pixels and edge_filter: on by default; each switch and parameter read,
// a bad value refused at its line with its dotted key, an unknown key named.
TEST(ScenarioTest, DepthEdgeModelsAreReadAndCheckedAtTheirKey) {
  const Scenario defaults = ParseScenario(kRig, "test.yaml");
  EXPECT_TRUE(defaults.depth_noise.flying_pixels.enabled);
  EXPECT_TRUE(defaults.depth_noise.edge_filter.enabled);
  const Scenario scenario = ParseScenario(
      std::string(kRig) +
          "sensor_model:\n  flying_pixels: {enabled: false, edge_jump_mm: 40, max_other_share: "
          "0.3}\n  edge_filter: {enabled: false, close_delta_mm: 60, far_delta_mm: 35, "
          "max_delta_mm: 120, avg_delta_mm: 1, ab_std_dev_threshold: 0.1, ab_avg_min: 40, "
          "ab_sum_at_1m: 900}\n",
      "test.yaml");
  const sim::DepthNoiseConfig& noise = scenario.depth_noise;
  EXPECT_FALSE(noise.flying_pixels.enabled);
  EXPECT_DOUBLE_EQ(noise.flying_pixels.edge_jump_mm, 40.0);
  EXPECT_DOUBLE_EQ(noise.flying_pixels.max_other_share, 0.3);
  EXPECT_FALSE(noise.edge_filter.enabled);
  EXPECT_DOUBLE_EQ(noise.edge_filter.close_delta_mm, 60.0);
  EXPECT_DOUBLE_EQ(noise.edge_filter.far_delta_mm, 35.0);
  EXPECT_DOUBLE_EQ(noise.edge_filter.max_delta_mm, 120.0);
  EXPECT_DOUBLE_EQ(noise.edge_filter.avg_delta_mm, 1.0);
  EXPECT_DOUBLE_EQ(noise.edge_filter.ab_std_dev_threshold, 0.1);
  EXPECT_DOUBLE_EQ(noise.edge_filter.ab_avg_min, 40.0);
  EXPECT_DOUBLE_EQ(noise.edge_filter.ab_sum_at_1m, 900.0);
  EXPECT_EQ(ErrorOf(std::string(kRig) + "sensor_model:\n  depth_noise: true\n  flying_pixels:\n    "
                                        "max_other_share: 2\n"),
            "test.yaml:9: 'sensor_model.flying_pixels.max_other_share': must be between 0 and "
            "1, got 2");
  EXPECT_NE(ErrorOf(std::string(kRig) + "sensor_model:\n  edge_filter: {far_mm: 2}\n")
                .find("'sensor_model.edge_filter.far_mm'"),
            std::string::npos);
  // The optional artefacts: off by default, read when given.
  EXPECT_FALSE(defaults.depth_noise.multipath.enabled);
  EXPECT_FALSE(defaults.depth_noise.interference.enabled);
  const Scenario optional = ParseScenario(
      std::string(kRig) +
          "sensor_model:\n  multipath: {enabled: true, bias_mm: 30, radius_m: 0.2, height_m: "
          "0.05}\n  interference: {enabled: true, period_s: 3, duty: 0.5, bias_mm: 5, "
          "extra_noise_mm: 2}\n",
      "test.yaml");
  const sim::MultipathConfig& multipath = optional.depth_noise.multipath;
  EXPECT_TRUE(multipath.enabled);
  EXPECT_DOUBLE_EQ(multipath.bias_mm, 30.0);
  EXPECT_DOUBLE_EQ(multipath.radius_m, 0.2);
  EXPECT_DOUBLE_EQ(multipath.height_m, 0.05);
  const sim::InterferenceConfig& interference = optional.depth_noise.interference;
  EXPECT_TRUE(interference.enabled);
  EXPECT_DOUBLE_EQ(interference.period_s, 3.0);
  EXPECT_DOUBLE_EQ(interference.duty, 0.5);
  EXPECT_DOUBLE_EQ(interference.bias_mm, 5.0);
  EXPECT_DOUBLE_EQ(interference.extra_noise_mm, 2.0);
  EXPECT_NE(ErrorOf(std::string(kRig) + "sensor_model:\n  interference: {duty: 2}\n")
                .find("'sensor_model.interference.duty': must be between 0 and 1"),
            std::string::npos);
}

// fusion.multiview: the server's view error model, every value read and checked at its key.
TEST(ScenarioTest, TheMultiviewModelIsReadAndCheckedAtItsKey) {
  const Scenario scenario = ParseScenario(
      std::string(kRig) +
          "fusion:\n  multiview: {across_mm_per_m: 12, along_mm_per_m: 25, inferred_factor: 2, "
          "gate_z: 4, min_views: 3}\n",
      "test.yaml");
  EXPECT_DOUBLE_EQ(scenario.multiview.across_mm_per_m, 12.0);
  EXPECT_DOUBLE_EQ(scenario.multiview.along_mm_per_m, 25.0);
  EXPECT_DOUBLE_EQ(scenario.multiview.inferred_factor, 2.0);
  EXPECT_DOUBLE_EQ(scenario.multiview.gate_z, 4.0);
  EXPECT_EQ(scenario.multiview.min_views, 3);
  EXPECT_EQ(scenario.ServerConfig({"127.0.0.1", 1}).multiview.min_views, 3);
  EXPECT_EQ(ErrorOf(std::string(kRig) + "fusion:\n  multiview:\n    inferred_factor: 0.5\n"),
            "test.yaml:8: 'fusion.multiview.inferred_factor': must be between 1 and 100, got 0.5");
  EXPECT_NE(ErrorOf(std::string(kRig) + "fusion:\n  kalman: {}\n").find("'fusion.kalman'"),
            std::string::npos);
}

// rig.calibration: the rig is told the file's poses; the simulated sensors stay where they
// were (the mounting error becomes the rest), the plane may then be off by up to 0.5 m; a
// missing file, sensor or field is an error at the key.
TEST(ScenarioTest, ARigRunsWithACalibrationFile) {
  const std::string dir = ::testing::TempDir();
  const std::string path = dir + "/calibration_test.json";
  {
    std::ofstream file(path);
    file << R"({"sensors": {
      "k1": {"position_m": [0.0, 0.0, 1.35], "yaw_deg": 43.73, "pitch_deg": 0.0, "roll_deg": 0.0},
      "k2": {"position_m": [4.62, 0.03, 1.40], "yaw_deg": 137.0, "pitch_deg": -1.0, "roll_deg": 0.5},
      "k3": {"position_m": [2.3, 4.6, 1.35], "yaw_deg": 270.0, "pitch_deg": 0.0, "roll_deg": 0.0}}})";
  }
  const std::string with_error = R"(rig:
  sensors:
    - {name: k1, position_m: [0, 0, 1.35], yaw_deg: 43.73}
    - {name: k2, position_m: [4.6, 0, 1.35], yaw_deg: 136.27, mounting_error: {position_m: [0.02, 0.0, 0.05], yaw_deg: 1.0}}
    - {name: k3, position_m: [2.3, 4.6, 1.35], yaw_deg: 270}
)";
  const Scenario plain = ParseScenario(with_error, "test.yaml");
  const Scenario calibrated = ParseScenario(with_error, "test.yaml", {"rig.calibration=" + path});
  EXPECT_EQ(calibrated.calibration_file, path);
  const core::SensorPlacement told = calibrated.sensors[1].placement;
  EXPECT_DOUBLE_EQ(told.p_WC_m.y, 0.03);
  EXPECT_DOUBLE_EQ(told.p_WC_m.z, 1.40);
  EXPECT_DOUBLE_EQ(told.yaw_deg, 137.0);
  EXPECT_DOUBLE_EQ(told.pitch_deg, -1.0);
  for (std::size_t i = 0; i < 3; ++i) {
    const core::SensorPlacement a = plain.sensors[i].TruePlacement();
    const core::SensorPlacement b = calibrated.sensors[i].TruePlacement();
    EXPECT_NEAR((a.p_WC_m - b.p_WC_m).Norm(), 0.0, 1e-12) << i;
    EXPECT_NEAR(a.yaw_deg, b.yaw_deg, 1e-12) << i;
    EXPECT_NEAR(a.pitch_deg, b.pitch_deg, 1e-12) << i;
    EXPECT_NEAR(a.roll_deg, b.roll_deg, 1e-12) << i;
  }
  EXPECT_DOUBLE_EQ(calibrated.Geometry().plane_tolerance_m, rig::kCalibratedPlaneToleranceM);
  EXPECT_DOUBLE_EQ(plain.Geometry().plane_tolerance_m, rig::kPlaneToleranceM);
  // Errors name the key and what is wrong.
  const auto error = [&](const std::string& json) {
    const std::string bad = dir + "/calibration_bad.json";
    std::ofstream(bad) << json;
    try {
      ParseScenario(with_error, "test.yaml", {"rig.calibration=" + bad});
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("{\"sensors\": {}}").find("'rig.calibration': '"), std::string::npos);
  EXPECT_NE(error("{\"sensors\": {}}").find("has no sensor 'k1'"), std::string::npos);
  EXPECT_NE(error("[1, 2").find("is not a calibration"), std::string::npos);
  EXPECT_NE(error(R"({"sensors": {"k1": {"position_m": [0, 0], "yaw_deg": 1}}})")
                .find("sensors.k1.position_m is not [x, y, z]"),
            std::string::npos);
  EXPECT_NE(error(R"({"sensors": {"k1": {"position_m": [0, 0, 1], "yaw_deg": "x"}}})")
                .find("sensors.k1.yaw_deg is not a number"),
            std::string::npos);
  EXPECT_NE(ErrorOf(with_error.substr(0, with_error.find("  sensors:")) +
                    "  calibration: /nonexistent/calibration.json\n" +
                    with_error.substr(with_error.find("  sensors:")))
                .find("test.yaml:2: 'rig.calibration': cannot open the calibration file"),
            std::string::npos);
}

// fusion.multiview.time_align is read; fusion.rate: frame makes the cycle one frame period
// (3 sensors + 1 fusion slot: slots of 33.333 / 4 ms), refuses an explicit slot_ms and sensors
// with different frame periods, naming them.
TEST(ScenarioTest, TheFusionRateSetsTheCycleToTheFramePeriod) {
  EXPECT_FALSE(
      ParseScenario(std::string(kRig) + "fusion: {multiview: {time_align: false}}\n", "test.yaml")
          .multiview.time_align);
  const Scenario cycle = ParseScenario(kRig, "test.yaml");
  EXPECT_EQ(cycle.fusion_rate, Scenario::FusionRate::kCycle);
  EXPECT_DOUBLE_EQ(cycle.schedule.slot_ms, 15.0);
  const Scenario frame = ParseScenario(std::string(kRig) + "fusion: {rate: frame}\n", "test.yaml");
  EXPECT_EQ(frame.fusion_rate, Scenario::FusionRate::kFrame);
  EXPECT_DOUBLE_EQ(frame.schedule.slot_ms, 1000.0 / 30.0 / 4.0);
  const Scenario no_fusion_slot = ParseScenario(
      std::string(kRig) + "schedule: {fusion_slots: 0}\nfusion: {rate: frame}\n", "test.yaml");
  EXPECT_DOUBLE_EQ(no_fusion_slot.schedule.slot_ms, 1000.0 / 30.0 / 3.0);
  EXPECT_EQ(ErrorOf(std::string(kRig) + "schedule: {slot_ms: 10}\nfusion: {rate: frame}\n"),
            "test.yaml:7: 'fusion.rate': `frame` sets the slots from the frame period: leave "
            "out schedule.slot_ms");
  const std::string two_periods = R"(rig:
  sensors:
    - {name: k1, position_m: [0, 0, 1.35], yaw_deg: 43.73}
    - {name: k2, position_m: [4.6, 0, 1.35], yaw_deg: 136.27, device: {frame_period_ms: 66.667}}
    - {name: k3, position_m: [2.3, 4.6, 1.35], yaw_deg: 270}
fusion: {rate: frame}
)";
  EXPECT_NE(ErrorOf(two_periods).find("one frame period for every sensor; 'k2' has 66.667"),
            std::string::npos)
      << ErrorOf(two_periods);
  EXPECT_NE(ErrorOf(std::string(kRig) + "fusion: {rate: often}\n").find("'fusion.rate'"),
            std::string::npos);
}

// The band median's keys are read into the measurement and checked at their key, with the
// file's line; the choices are the enums'.
TEST(ScenarioTest, TheBandMediansKeysAreReadAndCheckedAtTheirKey) {
  const Scenario scenario = ParseScenario(
      std::string(kRig) +
          "measurement:\n  depth_source: patch_band_median\n  band_reference: densest_cluster\n"
          "  band_half_width_mm: 120\n"
          "  centre_offset_mm: {hip: 110, knee: 70, ankle: 45, target: 5}\n",
      "test.yaml");
  const rig::MeasurementConfig& m = scenario.measurement;
  EXPECT_EQ(m.depth_source, rig::MeasurementConfig::DepthSource::kPatchBandMedian);
  EXPECT_EQ(m.band_reference, rig::MeasurementConfig::BandReference::kDensestCluster);
  EXPECT_DOUBLE_EQ(m.band_half_width_mm, 120.0);
  EXPECT_DOUBLE_EQ(m.centre_offset_mm.hip, 110.0);
  EXPECT_DOUBLE_EQ(m.centre_offset_mm.knee, 70.0);
  EXPECT_DOUBLE_EQ(m.centre_offset_mm.ankle, 45.0);
  EXPECT_DOUBLE_EQ(m.centre_offset_mm.target, 5.0);
  EXPECT_EQ(ParseScenario(std::string(kRig) + "measurement: {band_reference: tracker_depth}\n",
                          "test.yaml")
                .measurement.band_reference,
            rig::MeasurementConfig::BandReference::kTrackerDepth);
  // Defaults: the paper's patch mean.
  EXPECT_EQ(ParseScenario(kRig, "test.yaml").measurement.depth_source,
            rig::MeasurementConfig::DepthSource::kDepthPatch);
  // Problems, at the key's line.
  EXPECT_EQ(ErrorOf(std::string(kRig) + "measurement:\n  band_half_width_mm: 0\n"),
            "test.yaml:7: 'measurement.band_half_width_mm': must be between 1 and 2000, got 0");
  EXPECT_EQ(ErrorOf(std::string(kRig) + "measurement:\n  centre_offset_mm:\n    knee: -5\n"),
            "test.yaml:8: 'measurement.centre_offset_mm.knee': must be between 0 and 500, got -5");
  EXPECT_EQ(ErrorOf(std::string(kRig) + "measurement: {depth_source: robust}\n"),
            "test.yaml:6: 'measurement.depth_source': must be one of: depth_patch, "
            "tracker_joint, patch_band_median; got 'robust'");
  EXPECT_EQ(ErrorOf(std::string(kRig) + "measurement: {band_reference: median}\n"),
            "test.yaml:6: 'measurement.band_reference': must be one of: tracker_depth, "
            "densest_cluster; got 'median'");
  EXPECT_NE(ErrorOf(std::string(kRig) + "measurement: {centre_offset_mm: {shoulder: 3}}\n")
                .find("'measurement.centre_offset_mm.shoulder': unknown key"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kRig) + "measurement: {centre_offset_mm: 80}\n")
                .find("'measurement.centre_offset_mm': expected a mapping"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kRig) + "measurement: {band_half_width_mm: wide}\n")
                .find("'measurement.band_half_width_mm': expected a number"),
            std::string::npos);
}

// Each section's values are checked as the section is read: its problem is the one reported
// even when a part of the file read later (here an unknown top-level key) has another.
TEST(ScenarioTest, ASectionsProblemIsReportedBeforeLaterOnes) {
  const std::string later = "colour: red\n";
  EXPECT_EQ(ErrorOf(std::string(kRig) + "schedule: {slot_ms: 0}\n" + later),
            "test.yaml:6: 'schedule.slot_ms': must be between 0.001 and 60000, got 0");
  EXPECT_EQ(ErrorOf(std::string(kRig) + "sync: {window_size: 3}\n" + later),
            "test.yaml:6: 'sync.window_size': must be at least min_samples (4), got 3");
  EXPECT_EQ(ErrorOf(std::string(kRig) + "measurement: {patch_px: 0}\n" + later),
            "test.yaml:6: 'measurement.patch_px': must be an integer between 1 and 512, got 0");
  EXPECT_EQ(ErrorOf(std::string(kRig) + "network: {link: {loss_pct: 150}}\n" + later),
            "test.yaml:6: 'network.link.loss_pct': must be between 0 and 100, got 150");
  EXPECT_NE(ErrorOf(std::string(kRig) + later).find("'colour': unknown key"), std::string::npos);
}

TEST(ScenarioTest, ImpossibleGeometriesAreErrors) {
  EXPECT_NE(ErrorOf("rig:\n  sensors:\n    - {name: a, position_m: [0, 0, 1]}\n"
                    "    - {name: b, position_m: [1, 0, 1]}\n")
                .find("at least 3 sensors"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf("rig:\n  sensors:\n    - {name: a, position_m: [0, 0, 1]}\n"
              "    - {name: a, position_m: [1, 0, 1]}\n    - {name: c, position_m: [0, 1, 1]}\n")
          .find("two sensors are named 'a'"),
      std::string::npos);
  EXPECT_NE(
      ErrorOf("rig:\n  sensors:\n    - {name: a, position_m: [0, 0, 1]}\n"
              "    - {name: b, position_m: [0, 0, 1]}\n    - {name: c, position_m: [0, 1, 1]}\n")
          .find("apart"),
      std::string::npos);
  EXPECT_NE(
      ErrorOf(
          "rig:\n  sensors:\n    - {name: a, position_m: [0, 0, 1]}\n"
          "    - {name: b, position_m: [1, 0, 1]}\n    - {name: c, position_m: [2, 0.001, 1]}\n")
          .find("collinear"),
      std::string::npos);
}

TEST(ScenarioTest, ImageSizesMustAgree) {
  const std::string error = ErrorOf(
      "rig:\n  sensors:\n    - {name: a, position_m: [0, 0, 1]}\n"
      "    - {name: b, position_m: [4, 0, 1], intrinsics: {width_px: 640}}\n"
      "    - {name: c, position_m: [2, 4, 1]}\n");
  EXPECT_NE(error.find("test.yaml:4: 'rig.sensors[1].intrinsics'"), std::string::npos) << error;
}

TEST(ScenarioTest, MissingPiecesAreErrors) {
  EXPECT_NE(ErrorOf("name: x\n").find("'rig': missing"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("empty"), std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kRig) + "checks:\n  - {name: c, metric: fused.min}\n")
                .find("a min, a max"),
            std::string::npos);
  EXPECT_NE(ErrorOf("rig:\n  sensors:\n    - {name: k1}\n").find("needs a position"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kRig) + "server: {address: nowhere}\n").find("address:port"),
            std::string::npos);
}

// A metric no run of the scenario can have is an error at load, before any run, with the
// closest one it can have; a metric the scenario can have loads (measured or not).
TEST(ScenarioTest, ChecksAndReferencesNameMetricsTheScenarioCanHave) {
  const std::string typo = ErrorOf(std::string(kRig) +
                                   "checks:\n  - {name: c, metric: accuracy.trilateraton.rmse_mm, "
                                   "max: 5}\n");
  EXPECT_NE(typo.find("test.yaml:7: 'checks[0].metric': unknown metric "
                      "'accuracy.trilateraton.rmse_mm'"),
            std::string::npos)
      << typo;
  EXPECT_NE(typo.find("did you mean 'accuracy.trilateration.rmse_mm'"), std::string::npos) << typo;
  // A sensor the rig does not have, in a reference figure (line 8).
  const std::string sensor = ErrorOf(std::string(kRig) +
                                     "reference:\n  accuracy.trilateration.rmse_mm: 12\n"
                                     "  timing.per_sensor.k4.max_error_ms: 3\n");
  EXPECT_NE(sensor.find("test.yaml:8: 'reference.timing.per_sensor.k4.max_error_ms'"),
            std::string::npos)
      << sensor;
  // The board scene has a target and no hips; the walk has hips and no target.
  EXPECT_NE(ErrorOf(std::string(kRig) + "checks:\n  - {metric: fused.target, min: 1}\n")
                .find("unknown metric 'fused.target'"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(std::string(kRig) +
                    "checks:\n"
                    "  - {metric: accuracy.single_k3.per_joint.ankle_right.std_mm.2, max: 50}\n"
                    "  - {metric: fusion_failures.trilateration.hip_left.negative_radicand, "
                    "max: 0}\n"
                    "  - {metric: tracking.k2.knee_left.inferred, max: 10}\n"
                    "  - {metric: fused.min, min: 10}\n"
                    "  - {metric: timing.sync_error_ms.per_sensor.k1.max, max: 1}\n"
                    "  - {metric: geometry_preview.points.ankle_left.in_view_pct.k2, min: 95}\n"),
            "");
}

TEST(ScenarioTest, AKeyGivenTwiceIsAnError) {
  const std::string error = ErrorOf(std::string(kRig) + "seed: 3\nseed: 4\n");
  EXPECT_NE(error.find("'seed': given twice"), std::string::npos) << error;
  EXPECT_NE(error.find("test.yaml:7:"), std::string::npos) << error;
}

TEST(ScenarioTest, MalformedYamlNamesTheLine) {
  const std::string error = ErrorOf("name: x\nrig: [\n");
  EXPECT_NE(error.find("not valid YAML"), std::string::npos) << error;
  EXPECT_NE(error.find("test.yaml:"), std::string::npos) << error;
}

TEST(ScenarioTest, LoadScenarioReportsAMissingFile) {
  try {
    LoadScenario("/nonexistent/scenario.yaml");
    FAIL() << "expected an error";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/scenario.yaml: cannot open"),
              std::string::npos);
  }
}

// Each shipped scenario loads with every check and reference figure of its file (read here
// with yaml-cpp directly), in the file's order.
TEST(ScenarioTest, ShippedScenariosLoad) {
  // Every scenarios/*.yaml (at least the six shipped when this was written).
  std::vector<std::string> names;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(TRIGAIT_SOURCE_DIR) + "/scenarios")) {
    if (entry.path().extension() == ".yaml") names.push_back(entry.path().filename().string());
  }
  EXPECT_GE(names.size(), 6u);
  for (const std::string& name : names) {
    const std::string path = std::string(TRIGAIT_SOURCE_DIR) + "/scenarios/" + name;
    const Scenario scenario = LoadScenario(path);
    const YAML::Node file = YAML::LoadFile(path);
    EXPECT_EQ(scenario.sensors.size(), file["rig"]["sensors"].size()) << name;
    EXPECT_EQ(scenario.sensors.size(), std::string(name) == "rig5_walk.yaml" ? 5u : 3u) << name;
    ASSERT_TRUE(file["checks"].IsSequence()) << name;
    ASSERT_GE(file["checks"].size(), 3u) << name;
    ASSERT_EQ(scenario.checks.size(), file["checks"].size()) << name;
    for (std::size_t i = 0; i < scenario.checks.size(); ++i) {
      EXPECT_EQ(scenario.checks[i].metric, file["checks"][i]["metric"].as<std::string>())
          << name << " check " << i;
    }
    EXPECT_EQ(scenario.reference.size(), file["reference"] ? file["reference"].size() : 0u) << name;
  }
}

}  // namespace
}  // namespace trigait::harness
