// LoadScenario and ParseScenario: the strict reader of scenario files. The reader checks the
// file's shape (keys, types, lists) and the values only the harness uses (the run's length,
// mounting errors, checks); every value a component uses is validated by that component's own
// Problems() (core/config_check.h), asked here with the file's line, so that `trigait check`
// and `trigait run` accept exactly the same values.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string_view>
#include <utility>

#include "core/random.h"
#include "harness/checks.h"
#include "harness/results.h"
#include "harness/scenario.h"
#include "harness/scenario_override.h"
#include "harness/yaml_map.h"
#include "rig/datagram_auth.h"
#include "rig/geometry_check.h"
#include "sim/bvh.h"

namespace trigait::harness {
namespace {

// The simulated server's host name: no sensor may have it (simulation_run.cc).
constexpr char kServerHostName[] = "server";

// The longest run a scenario may ask for: a day (estimates are streamed to their files, so a
// run's memory does not grow with its length).
constexpr double kMaxDurationS = 86400.0;

void ReadEndpoint(YamlMap& map, const std::string& key, core::Endpoint& out,
                  bool allow_any_port = false) {
  std::string text;
  const YAML::Node value = map.node()[key];
  map.Read(key, text);
  if (!value) return;
  const auto endpoint = core::Endpoint::Parse(text, allow_any_port);
  if (!endpoint) map.Fail(map.KeyPath(key), value, "expected \"address:port\", got '" + text + "'");
  out = *endpoint;
}

// A clock's keys (netsim::ClockConfig validates them).
void ReadClock(YamlMap& map, netsim::ClockConfig& clock) {
  map.Read("offset_ms", clock.offset_ms);
  map.Read("drift_ppm", clock.drift_ppm);
  map.Read("read_granularity_us", clock.read_granularity_us);
  map.Read("wakeup_latency_us_mean", clock.wakeup_latency_us_mean);
  map.Read("wakeup_latency_us_std", clock.wakeup_latency_us_std);
  map.Read("timer_tick_us", clock.timer_tick_us);
  map.Read("stall_pct", clock.stall_pct);
  map.Read("stall_ms_mean", clock.stall_ms_mean);
  map.Read("stall_ms_std", clock.stall_ms_std);
  map.Read("coarse_timer_tick_us", clock.coarse_timer_tick_us);
  map.Read("coarse_tick_pct", clock.coarse_tick_pct);
  map.Read("coarse_tick_period_s", clock.coarse_tick_period_s);
  map.Read("receive_stamp_in_loop", clock.receive_stamp_in_loop);
  map.RejectUnknown();
  map.Check(clock.Problems());
}

void ReadIntrinsics(YamlMap& map, core::CameraIntrinsics& k) {
  map.Read("width_px", k.width_px);
  map.Read("height_px", k.height_px);
  map.Read("fx_px", k.fx_px);
  map.Read("fy_px", k.fy_px);
  map.Read("cx_px", k.cx_px);
  map.Read("cy_px", k.cy_px);
  map.Read("k1", k.k1);
  map.Read("k2", k.k2);
  map.Read("k3", k.k3);
  map.Read("p1", k.p1);
  map.Read("p2", k.p2);
  map.RejectUnknown();
}

// How far a real sensor may be off its calibration: 1 m and 45 degrees per angle.
void ReadMountingError(YamlMap& map, MountingError& error) {
  map.ReadVec3("position_m", error.position_m);
  const core::Vec3& p = error.position_m;
  if (!(p.IsFinite() && std::abs(p.x) <= 1.0 && std::abs(p.y) <= 1.0 && std::abs(p.z) <= 1.0)) {
    map.Fail(map.KeyPath("position_m"), map.node()["position_m"], "each offset must be within 1 m");
  }
  map.ReadNumber("yaw_deg", error.yaw_deg, -45.0, 45.0);
  map.ReadNumber("pitch_deg", error.pitch_deg, -45.0, 45.0);
  map.ReadNumber("roll_deg", error.roll_deg, -45.0, 45.0);
  map.RejectUnknown();
}

SensorSetup ReadSensor(YamlMap& map) {
  SensorSetup sensor;
  // The calibrated placement.
  map.Read("name", sensor.placement.name);
  if (sensor.placement.name.empty())
    map.Fail(map.KeyPath("name"), map.node(), "every sensor needs a name");
  if (sensor.placement.name == kServerHostName) {
    map.Fail(map.KeyPath("name"), map.node()["name"],
             "'server' is the name of the rig's server host; give the sensor another name");
  }
  if (!map.Has("position_m"))
    map.Fail(map.KeyPath("position_m"), map.node(), "every sensor needs a position");
  map.ReadVec3("position_m", sensor.placement.p_WC_m);
  map.Read("yaw_deg", sensor.placement.yaw_deg);
  map.Read("pitch_deg", sensor.placement.pitch_deg);
  map.Read("roll_deg", sensor.placement.roll_deg);
  if (auto k = map.Child("intrinsics")) ReadIntrinsics(*k, sensor.placement.intrinsics);
  map.Check(sensor.placement.Problems());

  // The real pose: the calibration plus the mounting error, itself a placement.
  if (auto error = map.Child("mounting_error")) {
    ReadMountingError(*error, sensor.mounting_error);
    core::ConfigProblems problems = sensor.TruePlacement().Problems();
    for (core::ConfigProblem& problem : problems) {
      problem.message = "the real pose (calibration plus this error) is impossible: its " +
                        problem.field + " " + problem.message;
    }
    error->Check(problems);
  }

  // The sensor PC's clock and the device's frame timing.
  if (auto clock = map.Child("clock")) ReadClock(*clock, sensor.host_clock);
  if (auto device = map.Child("device")) {
    sim::SensorTimingConfig& timing = sensor.device;
    device->Read("frame_period_ms", timing.frame_period_ms);
    sensor.frame_phase_from_seed = !device->Has("frame_phase_ms");
    device->Read("frame_phase_ms", timing.frame_phase_ms);
    device->Read("drift_ppm", timing.device_drift_ppm);
    device->Read("clock_offset_s", timing.device_clock_offset_s);
    device->Read("transfer_latency_ms", timing.transfer_latency_ms);
    device->RejectUnknown();
    device->Check(timing.Problems(),
                  {{"device_drift_ppm", "drift_ppm"}, {"device_clock_offset_s", "clock_offset_s"}});
  }
  ReadEndpoint(map, "address", sensor.address, /*allow_any_port=*/true);
  map.RejectUnknown();
  return sensor;
}

void ReadScene(YamlMap& map, sim::SceneConfig& scene) {
  const int kind = map.ReadChoice("kind", {"walk", "static_board"});
  if (kind == 1) scene.kind = sim::SceneConfig::Kind::kStaticBoard;
  if (auto walk = map.Child("walk")) {
    sim::WalkConfig& w = scene.walk;
    walk->Read("clip", w.clip_path);
    // The clip's joints by trigait's names, for a naming the known ones do not cover.
    if (const YAML::Node joint_map = walk->Take("joint_map")) {
      if (!joint_map.IsMap()) {
        walk->Fail(walk->KeyPath("joint_map"), joint_map,
                   "expected trigait's joint names mapped to the clip's, e.g. {LeftUpLeg: lThigh}");
      }
      const std::vector<std::string>& known = sim::CanonicalJointNames();
      for (const auto& entry : joint_map) {
        const std::string name = entry.first.IsScalar() ? entry.first.Scalar() : "";
        if (std::find(known.begin(), known.end(), name) == known.end()) {
          std::string list;
          for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
          walk->Fail(walk->KeyPath("joint_map." + name), entry.first,
                     "'" + name + "' is not a joint trigait reads (one of " + list + ")");
        }
        if (!entry.second.IsScalar() || entry.second.Scalar().empty()) {
          walk->Fail(walk->KeyPath("joint_map." + name), entry.second,
                     "expected the clip's name of the joint");
        }
        w.joint_map[name] = entry.second.Scalar();
      }
    }
    // A TRC recording's standing trial, and its markers by role.
    walk->Read("static_trial", w.static_trial_path);
    if (const YAML::Node markers = walk->Take("markers")) {
      if (!markers.IsMap()) {
        walk->Fail(walk->KeyPath("markers"), markers,
                   "expected marker roles mapped to marker names, e.g. {r_heel: RHEE}");
      }
      const std::vector<std::string>& roles = sim::MarkerRoleNames();
      for (const auto& entry : markers) {
        const std::string role = entry.first.IsScalar() ? entry.first.Scalar() : "";
        const std::string path = walk->KeyPath("markers." + role);
        if (std::find(roles.begin(), roles.end(), role) == roles.end()) {
          std::string list;
          for (const std::string& r : roles) list += (list.empty() ? "" : ", ") + r;
          walk->Fail(path, entry.first,
                     "'" + role + "' is not a marker role (one of " + list + ")");
        }
        std::vector<std::string> names;
        if (entry.second.IsScalar()) names.push_back(entry.second.Scalar());
        if (entry.second.IsSequence()) {
          for (const auto& item : entry.second) {
            if (!item.IsScalar()) walk->Fail(path, item, "expected a marker name");
            names.push_back(item.Scalar());
          }
        }
        if (names.empty() || std::any_of(names.begin(), names.end(),
                                         [](const std::string& n) { return n.empty(); })) {
          walk->Fail(path, entry.second, "expected a marker name or a list of them");
        }
        w.markers[role] = names;
      }
    }
    walk->Read("subject_height_m", w.subject_height_m);
    walk->ReadVec3("line_start_m", w.line_start_m);
    walk->ReadVec3("line_end_m", w.line_end_m);
    const YAML::Node steps = walk->Take("script_steps");
    if (steps) {
      if (!steps.IsSequence() || steps.size() == 0) {
        walk->Fail(walk->KeyPath("script_steps"), steps,
                   "expected a list of step counts, e.g. [3, -4, 4]");
      }
      w.script_steps.clear();
      for (const YAML::Node& step : steps) {
        int count = 0;
        try {
          count = step.as<int>();
        } catch (const YAML::Exception&) {
          walk->Fail(walk->KeyPath("script_steps"), step,
                     "expected an integer, got '" + step.Scalar() + "'");
        }
        w.script_steps.push_back(count);
      }
    }
    walk->Read("repeat_script", w.repeat_script);
    walk->Read("turn_duration_s", w.turn_duration_s);
    walk->Read("start_offset_s", w.start_offset_s);
    walk->Read("fit_script_to_line", w.fit_script_to_line);
    walk->RejectUnknown();
  }
  if (auto board = map.Child("board")) {
    sim::BoardConfig& b = scene.board;
    board->ReadVec3("center_m", b.p_W_center_m);
    board->Read("width_m", b.width_m);
    board->Read("height_m", b.height_m);
    board->Read("thickness_m", b.thickness_m);
    board->Read("yaw_deg", b.yaw_deg);
    board->RejectUnknown();
  }
  map.RejectUnknown();
  map.Check(scene.Problems());
}

void ReadChecks(YamlMap& map, std::vector<Check>& checks) {
  const YAML::Node list = map.Take("checks");
  if (!list) return;
  if (!list.IsSequence()) map.Fail("checks", list, "expected a list of checks");
  for (std::size_t i = 0; i < list.size(); ++i) {
    YamlMap item(list[i], "checks[" + std::to_string(i) + "]", map.file());
    Check check;
    check.line = item.Line(list[i]);
    item.Read("name", check.name);
    item.Read("metric", check.metric);
    if (check.metric.empty())
      item.Fail(item.KeyPath("metric"), list[i], "every check needs a metric");
    if (check.name.empty()) check.name = check.metric;
    if (!item.Has("min") && !item.Has("max")) {
      item.Fail(item.KeyPath("min"), list[i], "a check needs a min, a max or both");
    }
    item.ReadNumber("min", check.min, -1e300, 1e300);
    item.ReadNumber("max", check.max, -1e300, 1e300);
    if (check.min > check.max) {
      item.Fail(item.KeyPath("min"), list[i]["min"],
                "min " + core::FormatNumber(check.min) + " is above max " +
                    core::FormatNumber(check.max) + ": no value can pass");
    }
    item.RejectUnknown();
    checks.push_back(check);
  }
}

// faults: a list of {kind, host, start_s, end_s (or at_s), parameters}. Hosts are the sensors'
// names or "server"; the times lie within the run.
void ReadFaults(YamlMap& map, Scenario& scenario) {
  const YAML::Node list = map.Take("faults");
  if (!list) return;
  if (!list.IsSequence()) map.Fail("faults", list, "expected a list of faults");
  const std::vector<std::string> kinds = {
      "partition",  "burst_loss",     "duplicate",    "reorder",       "bandwidth",
      "clock_step", "frequency_jump", "client_crash", "sensor_outage", "tamper",
      "replay",     "spoof",          "sync_flood"};
  for (std::size_t i = 0; i < list.size(); ++i) {
    YamlMap item(list[i], "faults[" + std::to_string(i) + "]", map.file());
    FaultSpec fault;
    fault.line = item.Line(list[i]);
    const int kind = item.ReadChoice("kind", kinds);
    if (kind < 0) item.Fail(item.KeyPath("kind"), list[i], "every fault needs a kind");
    fault.kind = static_cast<FaultSpec::Kind>(kind);
    // Where: a host of the run.
    item.Read("host", fault.host);
    const bool on_sensor =
        std::any_of(scenario.sensors.begin(), scenario.sensors.end(),
                    [&](const SensorSetup& sensor) { return sensor.placement.name == fault.host; });
    const bool sensor_kind = fault.kind == FaultSpec::Kind::kClientCrash ||
                             fault.kind == FaultSpec::Kind::kSensorOutage ||
                             fault.kind == FaultSpec::Kind::kSpoof;
    if (fault.host.empty() && !fault.IsNetworkFault() &&
        fault.kind != FaultSpec::Kind::kSyncFlood) {
      item.Fail(item.KeyPath("host"), list[i],
                std::string("a ") + kinds[static_cast<std::size_t>(kind)] + " fault needs a host");
    }
    if (!fault.host.empty() && !on_sensor && (sensor_kind || fault.host != kServerHostName)) {
      item.Fail(item.KeyPath("host"), item.node()["host"],
                "no " + std::string(sensor_kind ? "sensor" : "host") + " is called '" + fault.host +
                    "'" + (sensor_kind ? "" : " (a sensor's name, or server)"));
    }
    // When: an instant, or an interval within the run.
    if (fault.IsInstantaneous()) {
      if (!item.Has("at_s")) item.Fail(item.KeyPath("at_s"), list[i], "needs at_s, the instant");
      item.ReadNumber("at_s", fault.start_s, 0.0, scenario.duration_s);
      fault.end_s = fault.start_s;
    } else {
      if (!item.Has("start_s") || !item.Has("end_s")) {
        item.Fail(item.KeyPath("start_s"), list[i], "needs start_s and end_s");
      }
      item.ReadNumber("start_s", fault.start_s, 0.0, scenario.duration_s);
      item.ReadNumber("end_s", fault.end_s, 0.0, kMaxDurationS);
      if (fault.end_s <= fault.start_s) {
        item.Fail(item.KeyPath("end_s"), item.node()["end_s"],
                  "must be after start_s (" + core::FormatNumber(fault.start_s) + ")");
      }
    }
    // What: each kind's parameters (a parameter of another kind is an unknown key).
    netsim::LinkFault& link = fault.link;
    switch (fault.kind) {
      case FaultSpec::Kind::kBurstLoss:
        item.Read("good_to_bad_pct", link.good_to_bad_pct);
        item.Read("bad_to_good_pct", link.bad_to_good_pct);
        item.Read("loss_good_pct", link.loss_good_pct);
        item.Read("loss_bad_pct", link.loss_bad_pct);
        break;
      case FaultSpec::Kind::kDuplicate:
        item.Read("duplicate_pct", link.duplicate_pct);
        break;
      case FaultSpec::Kind::kReorder:
        item.Read("reorder_pct", link.reorder_pct);
        item.Read("extra_delay_ms", link.extra_delay_ms);
        break;
      case FaultSpec::Kind::kBandwidth:
        item.Read("rate_kbit_s", link.rate_kbit_s);
        item.Read("queue_bytes", link.queue_bytes);
        break;
      case FaultSpec::Kind::kClockStep:
        if (!item.Has("step_ms")) item.Fail(item.KeyPath("step_ms"), list[i], "needs step_ms");
        item.ReadNumber("step_ms", fault.step_ms, -1e7, 1e7);
        if (fault.step_ms == 0.0) {
          item.Fail(item.KeyPath("step_ms"), item.node()["step_ms"], "a step of 0 is no fault");
        }
        break;
      case FaultSpec::Kind::kFrequencyJump:
        if (!item.Has("drift_ppm")) {
          item.Fail(item.KeyPath("drift_ppm"), list[i], "needs drift_ppm, the new drift");
        }
        item.ReadNumber("drift_ppm", fault.drift_ppm, -1000.0, 1000.0);
        break;
      case FaultSpec::Kind::kTamper:
        item.Read("tamper_pct", link.tamper_pct);
        break;
      case FaultSpec::Kind::kReplay:
        item.Read("replay_pct", link.replay_pct);
        item.Read("replay_delay_ms", link.replay_delay_ms);
        break;
      case FaultSpec::Kind::kSpoof:
      case FaultSpec::Kind::kSyncFlood:
        item.ReadNumber("rate_hz", fault.rate_hz, 0.1, 1e6);
        break;
      case FaultSpec::Kind::kPartition:
      case FaultSpec::Kind::kClientCrash:
      case FaultSpec::Kind::kSensorOutage:
        break;
    }
    item.RejectUnknown();
    if (fault.IsNetworkFault()) {
      // The times are checked above; the parameters as netsim checks them.
      link.start_true_ns = 0;
      link.end_true_ns = 1;
      item.Check(link.Problems());
    }
    scenario.faults.push_back(fault);
  }
}

// security: {authenticate: true} (a key made from the seed) or {key_file: PATH} (relative to
// the scenario's folder).
void ReadSecurity(YamlMap& top, Scenario& scenario) {
  auto security = top.Child("security");
  if (!security) return;
  bool authenticate = false;
  security->Read("authenticate", authenticate);
  security->Read("key_file", scenario.key_file);
  security->RejectUnknown();
  if (!scenario.key_file.empty()) {
    std::filesystem::path path(scenario.key_file);
    if (path.is_relative()) {
      path = std::filesystem::path(scenario.source_path).parent_path() / path;
    }
    try {
      scenario.key = rig::ReadKeyFile(path.string());
    } catch (const std::exception& e) {
      security->Fail(security->KeyPath("key_file"), security->node()["key_file"], e.what());
    }
    scenario.key_file = path.string();
  } else if (authenticate) {
    // Simulation: a key from the seed (the same run, the same key).
    core::Rng rng = core::Rng::Derive(scenario.seed, "rig_key");
    rig::RigKey key;
    for (std::size_t i = 0; i < key.bytes.size(); i += 8) {
      const std::uint64_t word = rng.NextU64();
      for (std::size_t b = 0; b < 8; ++b)
        key.bytes[i + b] = static_cast<std::uint8_t>(word >> (8 * b));
    }
    scenario.key = key;
  }
}

// rig.calibration: the rig is told the poses in a `trigait calibrate` calibration.json
// (sensors.NAME.{position_m, yaw_deg, pitch_deg, roll_deg}) instead of the file's; the
// simulated sensors stay where they really are (the file's pose plus its mounting error), so
// each mounting error becomes what is left between the truth and the calibration.
void ApplyCalibrationFile(const std::string& path_text, int line, Scenario& scenario) {
  const std::string& source = scenario.source_path;
  // (The messages are streamed: GCC 12 warns falsely of -Wrestrict on chains of +.)
  const auto fail = [&](std::initializer_list<std::string_view> parts) {
    std::ostringstream message;
    for (const std::string_view part : parts) message << part;
    throw ScenarioError(source, line, "rig.calibration", message.str());
  };
  // A relative path is relative to the scenario file's folder.
  std::filesystem::path path(path_text);
  if (path.is_relative()) path = std::filesystem::path(source).parent_path() / path;
  std::ifstream file(path);
  if (!file) fail({"cannot open the calibration file '", path.string(), "'"});
  const nlohmann::json json = nlohmann::json::parse(file, nullptr, false);
  if (json.is_discarded() || !json.is_object() || !json.contains("sensors") ||
      !json["sensors"].is_object()) {
    fail({"'", path.string(), "' is not a calibration (JSON with a \"sensors\" object)"});
  }
  const auto number = [&](const nlohmann::json& entry, const std::string& sensor,
                          const std::string& key) {
    if (!entry.contains(key) || !entry[key].is_number() ||
        !std::isfinite(entry[key].get<double>())) {
      fail({"'", path.string(), "': sensors.", sensor, ".", key, " is not a number"});
    }
    return entry[key].get<double>();
  };
  for (SensorSetup& sensor : scenario.sensors) {
    const std::string& name = sensor.placement.name;
    if (!json["sensors"].contains(name)) {
      fail({"'", path.string(), "' has no sensor '", name, "'"});
    }
    const nlohmann::json& entry = json["sensors"][name];
    const nlohmann::json position = entry.value("position_m", nlohmann::json());
    if (!position.is_array() || position.size() != 3 || !position[0].is_number() ||
        !position[1].is_number() || !position[2].is_number()) {
      fail({"'", path.string(), "': sensors.", name, ".position_m is not [x, y, z]"});
    }
    const core::SensorPlacement truth = sensor.TruePlacement();
    sensor.placement.p_WC_m = {position[0].get<double>(), position[1].get<double>(),
                               position[2].get<double>()};
    sensor.placement.yaw_deg = number(entry, name, "yaw_deg");
    sensor.placement.pitch_deg = number(entry, name, "pitch_deg");
    sensor.placement.roll_deg = number(entry, name, "roll_deg");
    sensor.mounting_error.position_m = truth.p_WC_m - sensor.placement.p_WC_m;
    sensor.mounting_error.yaw_deg = truth.yaw_deg - sensor.placement.yaw_deg;
    sensor.mounting_error.pitch_deg = truth.pitch_deg - sensor.placement.pitch_deg;
    sensor.mounting_error.roll_deg = truth.roll_deg - sensor.placement.roll_deg;
  }
  // Measured heights are not taped ones: the rig may leave one horizontal plane.
  scenario.plane_tolerance_m = rig::kCalibratedPlaneToleranceM;
  scenario.calibration_file = path.string();
}

// The rig: its sensors and what they must share.
void ReadRig(YamlMap& top, Scenario& scenario) {
  const std::string& source_name = top.file();
  auto rig_map = top.Child("rig");
  if (!rig_map) throw ScenarioError(source_name, 0, "rig", "missing: a scenario needs a rig");
  const int side = rig_map->ReadChoice("point_side", {"below", "above"});
  if (side == 1) scenario.point_side = rig::PointSide::kAbovePlane;
  const YAML::Node sensor_list = rig_map->Take("sensors");
  if (!sensor_list || !sensor_list.IsSequence()) {
    rig_map->Fail("rig.sensors", sensor_list ? sensor_list : rig_map->node(),
                  "expected a list of sensors");
  }
  for (std::size_t i = 0; i < sensor_list.size(); ++i) {
    YamlMap sensor(sensor_list[i], "rig.sensors[" + std::to_string(i) + "]", source_name);
    scenario.sensors.push_back(ReadSensor(sensor));
  }
  std::string calibration;
  rig_map->Read("calibration", calibration);
  if (!calibration.empty()) {
    ApplyCalibrationFile(calibration, rig_map->Line(rig_map->node()["calibration"]), scenario);
  }
  rig_map->RejectUnknown();
  // One renderer serves every simulated sensor: their images must be the same size.
  for (std::size_t i = 1; i < scenario.sensors.size(); ++i) {
    const core::CameraIntrinsics& a = scenario.sensors[0].placement.intrinsics;
    const core::CameraIntrinsics& b = scenario.sensors[i].placement.intrinsics;
    if (a.width_px != b.width_px || a.height_px != b.height_px) {
      throw ScenarioError(source_name, rig_map->Line(sensor_list[i]),
                          "rig.sensors[" + std::to_string(i) + "].intrinsics",
                          "every sensor's image must have the size of the first one's (" +
                              std::to_string(a.width_px) + "x" + std::to_string(a.height_px) + ")");
    }
  }
  if (const std::string problem = rig::CheckGeometry(scenario.Geometry()); !problem.empty()) {
    throw ScenarioError(source_name, rig_map->Line(sensor_list), "rig.sensors",
                        "impossible rig geometry: " + problem);
  }
}

// The production rig's parameters: schedule, sync, measurement (the rig's own validation).
void ReadRigParameters(YamlMap& top, Scenario& scenario) {
  if (auto schedule = top.Child("schedule")) {
    schedule->Read("slot_ms", scenario.schedule.slot_ms);
    schedule->Read("fusion_slots", scenario.schedule.fusion_slots);
    schedule->RejectUnknown();
    schedule->Check(scenario.schedule.Problems());
  }
  if (auto sync = top.Child("sync")) {
    sync->Read("burst_count", scenario.sync.burst_count);
    sync->Read("burst_interval_ms", scenario.sync.burst_interval_ms);
    sync->Read("poll_interval_s", scenario.sync.poll_interval_s);
    sync->Read("window_size", scenario.sync.window_size);
    sync->RejectUnknown();
    sync->Check(scenario.sync.Problems());
  }
  if (auto fusion = top.Child("fusion")) {
    if (auto multiview = fusion->Child("multiview")) {
      rig::MultiviewModel& m = scenario.multiview;
      multiview->Read("across_mm_per_m", m.across_mm_per_m);
      multiview->Read("along_mm_per_m", m.along_mm_per_m);
      multiview->Read("inferred_factor", m.inferred_factor);
      multiview->Read("border_px", m.border_px);
      multiview->Read("border_factor", m.border_factor);
      multiview->Read("gate_z", m.gate_z);
      multiview->Read("min_views", m.min_views);
      multiview->Read("time_align", m.time_align);
      multiview->Read("swap_repair", m.swap_repair);
      multiview->RejectUnknown();
    }
    if (auto filter = fusion->Child("filter")) {
      fusion::TrackingFilterConfig& f = scenario.filter;
      filter->Read("acceleration_sd_m_s2", f.acceleration_sd_m_s2);
      filter->Read("gate_chi2", f.gate_chi2);
      filter->Read("max_rejections", f.max_rejections);
      filter->Read("max_gap_s", f.max_gap_s);
      filter->Read("initial_velocity_sd_m_s", f.initial_velocity_sd_m_s);
      filter->RejectUnknown();
    }
    if (fusion->ReadChoice("rate", {"cycle", "frame"}) == 1) {
      scenario.fusion_rate = Scenario::FusionRate::kFrame;
      // The cycle becomes the sensors' frame period, so each cycle carries each sensor's next
      // frame: every sensor must run at one period, and the slots follow from it.
      if (top.Child("schedule") && top.Child("schedule")->Has("slot_ms")) {
        fusion->Fail("fusion.rate", fusion->node()["rate"],
                     "`frame` sets the slots from the frame period: leave out schedule.slot_ms");
      }
      const double period_ms = scenario.sensors.front().device.frame_period_ms;
      for (const SensorSetup& sensor : scenario.sensors) {
        if (std::abs(sensor.device.frame_period_ms - period_ms) > 1e-9) {
          fusion->Fail("fusion.rate", fusion->node()["rate"],
                       "`frame` needs one frame period for every sensor; '" +
                           sensor.placement.name + "' has " +
                           std::to_string(sensor.device.frame_period_ms) + " ms, '" +
                           scenario.sensors.front().placement.name + "' " +
                           std::to_string(period_ms) + " ms");
        }
      }
      scenario.schedule.slot_ms =
          period_ms / static_cast<double>(scenario.sensors.size() +
                                          static_cast<std::size_t>(scenario.schedule.fusion_slots));
    }
    fusion->RejectUnknown();
    core::ConfigCheck check;
    check.Nested("multiview", scenario.multiview.Problems())
        .Nested("filter", rig::FilterProblems(scenario.filter));
    fusion->Check(check.problems());
  }
  if (auto measurement = top.Child("measurement")) {
    rig::MeasurementConfig& m = scenario.measurement;
    measurement->Read("patch_px", m.patch_px);
    // Each choice's name, then its value at the same index.
    using Source = rig::MeasurementConfig::DepthSource;
    constexpr Source kSources[] = {Source::kDepthPatch, Source::kTrackerJoint,
                                   Source::kPatchBandMedian};
    const int source = measurement->ReadChoice(
        "depth_source", {"depth_patch", "tracker_joint", "patch_band_median"});
    if (source >= 0) m.depth_source = kSources[source];
    using Reference = rig::MeasurementConfig::BandReference;
    constexpr Reference kReferences[] = {Reference::kTrackerDepth, Reference::kDensestCluster};
    const int reference =
        measurement->ReadChoice("band_reference", {"tracker_depth", "densest_cluster"});
    if (reference >= 0) m.band_reference = kReferences[reference];
    measurement->Read("band_half_width_mm", m.band_half_width_mm);
    if (auto offsets = measurement->Child("centre_offset_mm")) {
      offsets->Read("hip", m.centre_offset_mm.hip);
      offsets->Read("knee", m.centre_offset_mm.knee);
      offsets->Read("ankle", m.centre_offset_mm.ankle);
      offsets->Read("target", m.centre_offset_mm.target);
      offsets->RejectUnknown();
    }
    measurement->RejectUnknown();
    measurement->Check(scenario.measurement.Problems());
  }
}

// sensor_model.tracker_errors: on by default (unless `enabled: false`); each effect can be
// switched off and every size set (sim/tracker_error.h).
void ReadTrackerErrors(YamlMap& map, sim::TrackerErrorConfig& errors) {
  map.Read("enabled", errors.enabled);
  map.Read("offsets", errors.offsets);
  map.Read("jitter", errors.jitter);
  map.Read("inferred", errors.inferred);
  map.Read("outliers", errors.outliers);
  map.Read("swaps", errors.swaps);
  map.Read("body_loss", errors.body_loss);
  const std::pair<const char*, sim::JointErrorSizes*> kinds[] = {{"hip", &errors.hip},
                                                                 {"knee", &errors.knee},
                                                                 {"ankle", &errors.ankle},
                                                                 {"target", &errors.target}};
  for (const auto& [name, sizes] : kinds) {
    if (auto kind = map.Child(name)) {
      kind->Read("common_offset_mm", sizes->common_offset_mm);
      kind->Read("view_offset_mm", sizes->view_offset_mm);
      kind->Read("jitter_mm_at_2m", sizes->jitter_mm_at_2m);
      kind->RejectUnknown();
    }
  }
  map.Read("jitter_rho_per_frame", errors.jitter_rho_per_frame);
  map.Read("along_ray_factor", errors.along_ray_factor);
  map.Read("side_view_gain", errors.side_view_gain);
  map.Read("inferred_jitter_factor", errors.inferred_jitter_factor);
  map.Read("inferred_neighbour_pull", errors.inferred_neighbour_pull);
  map.Read("outlier_rate_tracked", errors.outlier_rate_tracked);
  map.Read("outlier_rate_inferred", errors.outlier_rate_inferred);
  map.Read("outlier_radius_mm", errors.outlier_radius_mm);
  map.Read("window_frames", errors.window_frames);
  map.Read("swap_rate_per_window", errors.swap_rate_per_window);
  map.Read("side_view_deg", errors.side_view_deg);
  map.Read("body_loss_rate_per_window", errors.body_loss_rate_per_window);
  map.RejectUnknown();
  map.Check(errors.Problems());
}

// sensor_model.flying_pixels and sensor_model.edge_filter (sim/depth_noise.h): on by default;
// sensor_model.multipath and sensor_model.interference: off by default. Each can be switched
// and every parameter set (checked with the depth noise's config).
void ReadDepthEdges(YamlMap& model, sim::DepthNoiseConfig& noise) {
  if (auto flying = model.Child("flying_pixels")) {
    flying->Read("enabled", noise.flying_pixels.enabled);
    flying->Read("edge_jump_mm", noise.flying_pixels.edge_jump_mm);
    flying->Read("max_other_share", noise.flying_pixels.max_other_share);
    flying->RejectUnknown();
  }
  if (auto filter = model.Child("edge_filter")) {
    sim::EdgeFilterConfig& c = noise.edge_filter;
    filter->Read("enabled", c.enabled);
    filter->Read("close_delta_mm", c.close_delta_mm);
    filter->Read("far_delta_mm", c.far_delta_mm);
    filter->Read("max_delta_mm", c.max_delta_mm);
    filter->Read("avg_delta_mm", c.avg_delta_mm);
    filter->Read("ab_std_dev_threshold", c.ab_std_dev_threshold);
    filter->Read("ab_avg_min", c.ab_avg_min);
    filter->Read("ab_sum_at_1m", c.ab_sum_at_1m);
    filter->RejectUnknown();
  }
  // The optional artefacts, off by default (sim/depth_artifacts.h).
  if (auto multipath = model.Child("multipath")) {
    sim::MultipathConfig& c = noise.multipath;
    multipath->Read("enabled", c.enabled);
    multipath->Read("bias_mm", c.bias_mm);
    multipath->Read("radius_m", c.radius_m);
    multipath->Read("height_m", c.height_m);
    multipath->RejectUnknown();
  }
  if (auto interference = model.Child("interference")) {
    sim::InterferenceConfig& c = noise.interference;
    interference->Read("enabled", c.enabled);
    interference->Read("period_s", c.period_s);
    interference->Read("duty", c.duty);
    interference->Read("bias_mm", c.bias_mm);
    interference->Read("extra_noise_mm", c.extra_noise_mm);
    interference->RejectUnknown();
  }
}

// The sensor models of the simulated Kinects.
void ReadSensorModel(YamlMap& top, Scenario& scenario) {
  auto model = top.Child("sensor_model");
  if (!model) return;
  model->Read("depth_noise", scenario.depth_noise.enabled);
  ReadDepthEdges(*model, scenario.depth_noise);
  const int tracker = model->ReadChoice("tracker", {"occlusion", "ideal"});
  if (tracker == 1) scenario.tracker.mode = sim::TrackerConfig::Mode::kIdeal;
  model->Read("occlusion_margin_m", scenario.tracker.occlusion_margin_m);
  if (auto errors = model->Child("tracker_errors")) {
    // The ideal tracker reports the exact joint centres: errors on top would contradict it.
    if (tracker == 1) {
      throw ScenarioError(errors->file(), errors->Line(errors->node()),
                          "sensor_model.tracker_errors",
                          "the ideal tracker (sensor_model.tracker: ideal) has no errors; remove "
                          "this section or use tracker: occlusion");
    }
    ReadTrackerErrors(*errors, scenario.tracker_errors);
  }
  if (tracker == 1) scenario.tracker_errors.enabled = false;
  model->RejectUnknown();
  model->Check(scenario.depth_noise.Problems());
  model->Check(scenario.tracker.Problems());
}

// Every metric a check or reference names must be one a run of this scenario can have.
void CheckMetrics(const Scenario& scenario) {
  const nlohmann::json schema = ResultsSchema(scenario);
  for (std::size_t i = 0; i < scenario.checks.size(); ++i) {
    const Check& check = scenario.checks[i];
    const std::string problem = UnknownMetricProblem(schema, check.metric);
    if (!problem.empty()) {
      throw ScenarioError(scenario.source_path, check.line,
                          "checks[" + std::to_string(i) + "].metric", problem);
    }
  }
  for (const ReferenceFigure& reference : scenario.reference) {
    const std::string problem = UnknownMetricProblem(schema, reference.metric);
    if (!problem.empty()) {
      throw ScenarioError(scenario.source_path, reference.line, "reference." + reference.metric,
                          problem);
    }
  }
}

// Reads a parsed scenario tree (the file with its overrides applied) strictly.
Scenario ReadScenarioTree(const YAML::Node& root, const std::string& source_name) {
  Scenario scenario;
  scenario.source_path = source_name;
  YamlMap top(root, "", source_name);

  // Identity and run length.
  top.Read("name", scenario.name);
  top.Read("description", scenario.description);
  top.Read("seed", scenario.seed);
  top.ReadNumber("duration_s", scenario.duration_s, 0.1, kMaxDurationS);

  ReadRig(top, scenario);

  // The server and the network.
  if (auto server = top.Child("server")) {
    ReadEndpoint(*server, "address", scenario.server_address);
    if (auto clock = server->Child("clock")) ReadClock(*clock, scenario.server_clock);
    // The paper's server wrote its output file after each fusion, blocking its loop 2-7 ms.
    if (auto write = server->Child("output_write_ms")) {
      write->Read("min", scenario.server_output_write_ms_min);
      write->Read("max", scenario.server_output_write_ms_max);
      write->Read("pct", scenario.server_output_write_pct);
      write->RejectUnknown();
      core::ConfigCheck check;
      check.Range("min", scenario.server_output_write_ms_min, 0.0, 1000.0)
          .Range("max", scenario.server_output_write_ms_max, 0.0, 1000.0)
          .Range("pct", scenario.server_output_write_pct, 0.0, 100.0)
          .Require(scenario.server_output_write_ms_max >= scenario.server_output_write_ms_min,
                   "max", "must be at least min");
      write->Check(check.problems());
    }
    server->RejectUnknown();
  }
  if (auto network = top.Child("network")) {
    if (auto link = network->Child("link")) {
      link->Read("delay_ms_mean", scenario.link.delay_ms_mean);
      link->Read("delay_ms_jitter", scenario.link.delay_ms_jitter);
      link->Read("loss_pct", scenario.link.loss_pct);
      link->RejectUnknown();
      link->Check(scenario.link.Problems());
    }
    network->RejectUnknown();
  }

  ReadRigParameters(top, scenario);

  // The simulated world.
  if (auto scene = top.Child("scene")) {
    scenario.scene_line = scene->Line(scene->node());
    ReadScene(*scene, scenario.scene);
  }
  ReadSensorModel(top, scenario);
  ReadFaults(top, scenario);
  ReadSecurity(top, scenario);

  // Checks and reference figures.
  ReadChecks(top, scenario.checks);
  if (auto reference = top.Child("reference")) {
    for (const auto& entry : reference->node()) {
      const std::string metric = entry.first.Scalar();
      double value = 0.0;
      reference->ReadNumber(metric, value, -1e12, 1e12);
      scenario.reference.push_back({metric, value, reference->Line(entry.first)});
    }
    reference->RejectUnknown();
  }
  top.RejectUnknown();

  // What the run builds from the sections, as its components validate it: each client's and
  // the server's whole configuration (the sections' own checks above come first, with their
  // lines; this catches what only the combination can get wrong).
  for (std::size_t i = 0; i < scenario.sensors.size(); ++i) {
    top.Check(scenario.ClientConfig(static_cast<int>(i), scenario.server_address).Problems());
  }
  CheckMetrics(scenario);
  return scenario;
}

}  // namespace

Scenario ParseScenario(const std::string& yaml_text, const std::string& source_name,
                       const std::vector<std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(source_name, e.mark.line + 1, "", "not valid YAML: " + e.msg);
  }
  if (!root || root.IsNull()) throw ScenarioError(source_name, 0, "", "the file is empty");
  for (const std::string& assignment : overrides) ApplyOverride(root, assignment, source_name);
  try {
    return ReadScenarioTree(root, source_name);
  } catch (const ScenarioError& e) {
    // A value given with --set has no line in the file: say where it came from.
    const auto from_override = [&](const std::string& assignment) {
      const std::string path = assignment.substr(0, assignment.find('='));
      return e.key() == path || e.key().rfind(path + ".", 0) == 0 ||
             e.key().rfind(path + "[", 0) == 0;
    };
    if (e.line() == 0 && std::any_of(overrides.begin(), overrides.end(), from_override)) {
      throw ScenarioError(e.file(), 0, e.key(), e.message() + " (given with --set)");
    }
    throw;
  }
}

Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream file(path);
  if (!file) throw ScenarioError(path, 0, "", "cannot open the scenario file");
  std::stringstream text;
  text << file.rdbuf();
  return ParseScenario(text.str(), path, overrides);
}

}  // namespace trigait::harness
