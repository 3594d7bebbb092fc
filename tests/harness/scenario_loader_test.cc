// One validation per value: every number of a scenario that `trigait check` accepts is one the
// run accepts too. The loader asks each component's own Problems(), so the two cannot
// disagree; this test shows it, key by key, on a scenario that gives every key.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "harness/geometry_preview.h"
#include "harness/results.h"
#include "harness/scenario.h"
#include "harness/simulation_run.h"

namespace trigait::harness {
namespace {

// A scenario with every key the loader reads (so that each can be probed), on the paper's
// tilted rig, with small images (64 x 53 px, the Kinect's field of view) so that a run is
// cheap.
const char kFullScenario[] = R"(name: full
description: every key
seed: 3
duration_s: 0.3
rig:
  point_side: below
  sensors:
    - name: k1
      position_m: [0.0, 0.0, 2.2]
      yaw_deg: 48.01
      pitch_deg: -28.0
      roll_deg: 0.5
      mounting_error: {position_m: [0.01, 0.0, 0.0], yaw_deg: 0.2, pitch_deg: 0.1, roll_deg: 0.1}
      intrinsics: {width_px: 64, height_px: 53, fx_px: 45.68, fy_px: 45.68, cx_px: 31.86, cy_px: 25.67}
      clock: {offset_ms: 37.5, drift_ppm: 42.0, read_granularity_us: 1.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300, timer_tick_us: 0.0, stall_pct: 1.0, stall_ms_mean: 3.0, stall_ms_std: 5.0}
      device: {frame_period_ms: 33.333, frame_phase_ms: 5.0, drift_ppm: 25.0, clock_offset_s: 1.2, transfer_latency_ms: 2.0}
      address: "127.0.0.1:7611"
    - name: k2
      position_m: [3.6, 0.0, 2.2]
      yaw_deg: 131.99
      pitch_deg: -28.0
      intrinsics: {width_px: 64, height_px: 53, fx_px: 45.68, fy_px: 45.68, cx_px: 31.86, cy_px: 25.67}
      address: "127.0.0.1:7612"
    - name: k3
      position_m: [1.8, 4.6, 2.2]
      yaw_deg: 270.0
      pitch_deg: -28.0
      intrinsics: {width_px: 64, height_px: 53, fx_px: 45.68, fy_px: 45.68, cx_px: 31.86, cy_px: 25.67}
      address: "127.0.0.1:7613"
server:
  address: "127.0.0.1:7610"
  clock: {offset_ms: 0.0, drift_ppm: 1.0, read_granularity_us: 0.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300, timer_tick_us: 0.0, stall_pct: 0.0, stall_ms_mean: 0.0, stall_ms_std: 0.0}
network:
  link: {delay_ms_mean: 0.35, delay_ms_jitter: 0.15, loss_pct: 1.0}
schedule: {slot_ms: 15, fusion_slots: 1}
sync: {burst_count: 8, burst_interval_ms: 20, poll_interval_s: 1.0, window_size: 16}
measurement:
  patch_px: 20
  depth_source: patch_band_median
  band_reference: tracker_depth
  band_half_width_mm: 150
  centre_offset_mm: {hip: 100, knee: 70, ankle: 50, target: 5}
scene:
  kind: walk
  walk:
    clip: motion/cmu/07_04.bvh
    subject_height_m: 1.76
    line_start_m: [0.3, 2.0, 0.0]
    line_end_m: [3.3, 2.0, 0.0]
    script_steps: [3, -4, 4, -5, 3]
    repeat_script: true
    turn_duration_s: 1.0
    start_offset_s: 0.0
    fit_script_to_line: true
  board: {center_m: [0.915, 4.055, 0.41], width_m: 0.6, height_m: 0.6, thickness_m: 0.01, yaw_deg: 0.0}
sensor_model: {depth_noise: true, tracker: occlusion, occlusion_margin_m: 0.15}
faults:
  - {kind: burst_loss, start_s: 0.25, end_s: 0.28, good_to_bad_pct: 5, bad_to_good_pct: 30, loss_good_pct: 1, loss_bad_pct: 90}
  - {kind: partition, host: k2, start_s: 0.25, end_s: 0.27}
  - {kind: duplicate, host: k1, start_s: 0.25, end_s: 0.28, duplicate_pct: 10}
  - {kind: reorder, start_s: 0.25, end_s: 0.28, reorder_pct: 10, extra_delay_ms: 2}
  - {kind: bandwidth, host: server, start_s: 0.25, end_s: 0.28, rate_kbit_s: 500, queue_bytes: 4000}
  - {kind: clock_step, host: k3, at_s: 0.26, step_ms: 100}
  - {kind: frequency_jump, host: server, at_s: 0.26, drift_ppm: 50}
  - {kind: client_crash, host: k1, start_s: 0.26, end_s: 0.28}
  - {kind: sensor_outage, host: k2, start_s: 0.25, end_s: 0.28}
reference:
  timing.within_1ms_pct: 98.37
checks:
  - {name: fused, metric: fused.min, min: 0, max: 1000000}
)";

// The numbers a probe sets a value to: both signs across the magnitudes the components' limits
// lie at, zero, and a few small counts.
const double kProbeValues[] = {-1e6, -100, -1, 0, 0.001, 1, 3, 16, 45, 100, 1000, 1e6};

// The dotted path of every number in `node` ("rig.sensors[0].position_m[1]").
void NumberPaths(const YAML::Node& node, const std::string& path, std::vector<std::string>& paths) {
  if (node.IsScalar()) {
    double value = 0.0;
    if (YAML::convert<double>::decode(node, value)) paths.push_back(path);
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      NumberPaths(node[i], path + "[" + std::to_string(i) + "]", paths);
    }
  } else if (node.IsMap()) {
    for (const auto& entry : node) {
      const std::string key = entry.first.Scalar();
      NumberPaths(entry.second, path.empty() ? key : path + "." + key, paths);
    }
  }
}

// Every number of results.json is finite (the writer turns a NaN into null).
bool AllFinite(const nlohmann::json& node) {
  if (node.is_number()) return std::isfinite(node.get<double>());
  if (node.is_null()) return false;
  if (node.is_structured()) {
    for (const auto& member : node) {
      if (!AllFinite(member)) return false;
    }
  }
  return true;
}

// For every number of the full scenario and every probe value: when `trigait check`'s steps
// accept it (the loader, the scene's world, the geometry preview), a run of 0.3 s (past the
// clients' synchronization: measurements sent and fused) accepts it too and writes no NaN. The
// world and renderer are built once for every probe that leaves the walk as it is.
TEST(ScenarioLoaderTest, EveryValueCheckAcceptsTheRunAcceptsToo) {
  const std::string source = "full.yaml";
  const Scenario base = ParseScenario(kFullScenario, source);
  const std::unique_ptr<sim::World> base_world = BuildWorld(base);
  std::map<std::pair<int, int>, std::unique_ptr<sim::DepthRenderer>> renderers;
  std::vector<std::string> paths;
  NumberPaths(YAML::Load(kFullScenario), "", paths);
  ASSERT_GT(paths.size(), 80u);

  int accepted = 0, refused = 0, fused = 0;
  std::set<std::string> probed_sections;
  for (const std::string& path : paths) {
    // The checks' bounds and the reference figures are not components' values.
    if (path.rfind("checks", 0) == 0 || path.rfind("reference", 0) == 0) continue;
    probed_sections.insert(path.substr(0, path.find_first_of(".[")));
    for (const double value : kProbeValues) {
      const std::string assignment = path + "=" + core::FormatNumber(value);
      // What `trigait check` does: load, build the scene, preview the geometry.
      std::unique_ptr<sim::World> own_world;
      Scenario scenario;
      try {
        scenario = ParseScenario(kFullScenario, source, {assignment});
        if (path.rfind("scene.walk", 0) == 0) own_world = BuildWorld(scenario);
        PreviewGeometry(scenario, own_world ? *own_world : *base_world);
      } catch (const ScenarioError&) {
        ++refused;
        continue;
      }
      ++accepted;
      // What `trigait run` does, in the same world, for 0.3 s.
      sim::World& world = own_world ? *own_world : *base_world;
      const core::CameraIntrinsics& k = scenario.sensors[0].placement.intrinsics;
      std::unique_ptr<sim::DepthRenderer> own_renderer;
      sim::DepthRenderer* renderer = nullptr;
      if (own_world) {
        own_renderer = std::make_unique<sim::DepthRenderer>(world, k.width_px, k.height_px);
        renderer = own_renderer.get();
      } else {
        auto& shared = renderers[{k.width_px, k.height_px}];
        if (!shared) shared = std::make_unique<sim::DepthRenderer>(world, k.width_px, k.height_px);
        renderer = shared.get();
      }
      scenario.duration_s = 0.3;
      try {
        const RunOutput output = RunSimulationIn(scenario, world, *renderer);
        EXPECT_TRUE(AllFinite(BuildResults(output))) << assignment << ": a NaN in the results";
        fused += output.server_stats.trilaterations > 0 ? 1 : 0;
      } catch (const std::exception& e) {
        ADD_FAILURE() << "check accepts --set " << assignment << " but the run fails: " << e.what();
      }
    }
  }
  // Every section of the scenario was probed, with values both accepted and refused.
  EXPECT_EQ(probed_sections,
            (std::set<std::string>{"seed", "duration_s", "rig", "server", "network", "schedule",
                                   "sync", "measurement", "scene", "sensor_model", "faults"}));
  EXPECT_GT(accepted, 300);
  EXPECT_GT(fused, accepted / 2);  // most runs got as far as fusing
  EXPECT_GT(refused, 200);
}

// What the loader says of the full scenario with `assignments`: its error, or "accepted".
std::string Problem(const std::vector<std::string>& assignments) {
  try {
    ParseScenario(kFullScenario, "full.yaml", assignments);
  } catch (const ScenarioError& e) {
    return std::string(e.what());
  }
  return std::string("accepted");
}

// The values the issue found disagreeing: each is now refused at load, with the file's line,
// the key and the component's own rule.
TEST(ScenarioLoaderTest, ValuesTheRunCannotUseAreRefusedAtLoad) {
  EXPECT_EQ(Problem({"sync.window_size=3"}),
            "full.yaml: 'sync.window_size': must be at least min_samples (4), got 3 (given with "
            "--set)");
  EXPECT_EQ(Problem({"sync.burst_count=2"}),
            "full.yaml: 'sync.burst_count': must be at least min_samples (4): a shorter burst "
            "cannot synchronize the client, which would wait for the polls (given with --set)");
  EXPECT_EQ(Problem({"schedule.fusion_slots=0"}), "accepted");  // the paper's 45 ms design
  EXPECT_EQ(Problem({"network.link.delay_ms_mean=0"}),
            "full.yaml:34: 'network.link.delay_ms_jitter': a jitter (> 0) needs delay_ms_mean > "
            "0");
  EXPECT_EQ(Problem({"rig.sensors[0].device.drift_ppm=2e5"}),
            "full.yaml: 'rig.sensors[0].device.drift_ppm': must be between -100000 and 100000, "
            "got 200000 (given with --set)");
  EXPECT_EQ(Problem({"rig.sensors[1].name=server"}),
            "full.yaml: 'rig.sensors[1].name': 'server' is the name of the rig's server host; "
            "give the sensor another name (given with --set)");
  EXPECT_EQ(
      Problem({"rig.sensors[0].pitch_deg=-60", "rig.sensors[0].mounting_error.pitch_deg=-40"}),
      "full.yaml: 'rig.sensors[0].mounting_error.pitch_deg': the real pose (calibration plus "
      "this error) is impossible: its pitch_deg must be between -89 and 89, got -100 "
      "(given with --set)");
  // A problem of a key the file does not give points at its section's line.
  EXPECT_EQ(Problem({"sync={window_size: 3}"}),
            "full.yaml: 'sync.window_size': must be at least min_samples (4), got 3 (given with "
            "--set)");
}

// faults: each names its key when it cannot be used.
TEST(ScenarioLoaderTest, FaultsThatCannotHappenAreRefusedByKey) {
  EXPECT_EQ(Problem({}), "accepted");
  EXPECT_EQ(Problem({"faults[1].host=k9"}),
            "full.yaml: 'faults[1].host': no host is called 'k9' (a sensor's name, or server) "
            "(given with --set)");
  EXPECT_EQ(Problem({"faults[7].host=server"}),
            "full.yaml: 'faults[7].host': no sensor is called 'server' (given with --set)");
  EXPECT_EQ(Problem({"faults[1].end_s=0.2"}),
            "full.yaml: 'faults[1].end_s': must be after start_s (0.25) (given with --set)");
  EXPECT_EQ(
      Problem({"faults[1].start_s=0.5"}),
      "full.yaml: 'faults[1].start_s': must be between 0 and 0.3, got 0.5 (given with --set)");
  EXPECT_EQ(Problem({"faults[5].step_ms=0"}),
            "full.yaml: 'faults[5].step_ms': a step of 0 is no fault (given with --set)");
  EXPECT_EQ(Problem({"faults[0].good_to_bad_pct=150"}),
            "full.yaml: 'faults[0].good_to_bad_pct': must be between 0 and 100, got 150 (given "
            "with --set)");
  EXPECT_EQ(
      Problem({"faults[1].duplicate_pct=5"}),
      "full.yaml: 'faults[1].duplicate_pct': unknown key (see scenarios/README.md for the keys) "
      "(given with --set)");
  EXPECT_EQ(Problem({"faults[1].kind=meteor"}).substr(0, 40),
            std::string("full.yaml: 'faults[1].kind': must be one").substr(0, 40));
  EXPECT_EQ(Problem({"faults[8]={kind: clock_step, host: k1}"}),
            "full.yaml: 'faults[8].at_s': needs at_s, the instant (given with --set)");
  EXPECT_EQ(Problem({"faults[8]={kind: client_crash, start_s: 0.1, end_s: 0.2}"}),
            "full.yaml: 'faults[8].host': a client_crash fault needs a host (given with --set)");
}

// scene.walk.joint_map: trigait's joint names to the clip's; a name trigait does not read is
// named with the key.
TEST(ScenarioLoaderTest, AJointMapNamesTrigaitsJoints) {
  const Scenario scenario = ParseScenario(kFullScenario, "full.yaml",
                                          {"scene.walk.joint_map={LeftUpLeg: lThigh, Hips: hip}"});
  EXPECT_EQ(scenario.scene.walk.joint_map.at("LeftUpLeg"), "lThigh");
  EXPECT_EQ(scenario.scene.walk.joint_map.at("Hips"), "hip");
  try {
    static_cast<void>(
        ParseScenario(kFullScenario, "full.yaml", {"scene.walk.joint_map={Thigh: lThigh}"}));
    FAIL() << "accepted an unknown joint";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("scene.walk.joint_map.Thigh"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("LeftUpLeg"), std::string::npos) << e.what();
  }
  EXPECT_THROW(static_cast<void>(
                   ParseScenario(kFullScenario, "full.yaml", {"scene.walk.joint_map=[lThigh]"})),
               ScenarioError);
}

// A TRC marker recording: its standing trial and markers by role (a name or a list); a role
// trigait does not read is named with the key; a joint map is for BVH clips only, and a static
// trial and markers for TRC recordings only.
TEST(ScenarioLoaderTest, AMarkerRecordingNamesItsMarkersByRole) {
  const Scenario scenario =
      ParseScenario(kFullScenario, "full.yaml",
                    {"scene.walk.clip=lab/walk.trc", "scene.walk.static_trial=lab/static.trc",
                     "scene.walk.markers={r_heel: RCAL, l_wrist: [LWRA, LWRB]}"});
  EXPECT_TRUE(scenario.scene.walk.is_marker_recording());
  EXPECT_EQ(scenario.scene.walk.static_trial_path, "lab/static.trc");
  EXPECT_EQ(scenario.scene.walk.markers.at("r_heel"), std::vector<std::string>{"RCAL"});
  EXPECT_EQ(scenario.scene.walk.markers.at("l_wrist"), (std::vector<std::string>{"LWRA", "LWRB"}));
  const auto error = [](const std::vector<std::string>& sets) -> std::string {
    try {
      static_cast<void>(ParseScenario(kFullScenario, "full.yaml", sets));
    } catch (const ScenarioError& e) {
      return e.what();
    }
    return "";
  };
  const std::string unknown =
      error({"scene.walk.clip=lab/walk.trc", "scene.walk.markers={r_calcaneus: RCAL}"});
  EXPECT_NE(unknown.find("scene.walk.markers.r_calcaneus"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("r_heel"), std::string::npos) << unknown;
  EXPECT_NE(error({"scene.walk.clip=lab/walk.trc", "scene.walk.markers={r_heel: []}"})
                .find("scene.walk.markers.r_heel"),
            std::string::npos);
  const std::string map_on_trc =
      error({"scene.walk.clip=lab/walk.trc", "scene.walk.joint_map={LeftUpLeg: lThigh}"});
  EXPECT_NE(map_on_trc.find("joint_map"), std::string::npos) << map_on_trc;
  EXPECT_NE(map_on_trc.find("is for a BVH clip"), std::string::npos) << map_on_trc;
  const std::string static_on_bvh = error({"scene.walk.static_trial=lab/static.trc"});
  EXPECT_NE(static_on_bvh.find("static_trial"), std::string::npos) << static_on_bvh;
  EXPECT_NE(static_on_bvh.find("is for a TRC marker recording"), std::string::npos)
      << static_on_bvh;
}

}  // namespace
}  // namespace trigait::harness
