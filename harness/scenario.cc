#include "harness/scenario.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "harness/results.h"
#include "rig/geometry_check.h"

namespace trigait::harness {
namespace {

std::string FormatError(const std::string& file, int line, const std::string& key,
                        const std::string& message) {
  std::ostringstream text;
  text << file;
  if (line > 0) text << ":" << line;
  text << ": ";
  if (!key.empty()) text << "'" << key << "': ";
  text << message;
  return text.str();
}

// A YAML mapping being read: every key must be taken exactly once; what is left at the end is
// an unknown key, which is an error (a typo must not silently fall back to a default).
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string path, const std::string& file)
      : node_(node), path_(std::move(path)), file_(file) {
    if (!node_.IsMap()) Fail(path_, node_, "expected a mapping of keys");
    // A key given twice is an error (YAML forbids it; the parser would keep one silently).
    std::set<std::string> seen;
    for (const auto& entry : node_) {
      if (!seen.insert(entry.first.Scalar()).second) {
        Fail(KeyPath(entry.first.Scalar()), entry.first, "given twice");
      }
    }
  }

  int Line(const YAML::Node& node) const { return node.Mark().line + 1; }

  [[noreturn]] void Fail(const std::string& key, const YAML::Node& node,
                         const std::string& message) const {
    throw ScenarioError(file_, Line(node), key, message);
  }

  std::string KeyPath(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }

  // The node at `key`, or an invalid node if absent.
  YAML::Node Take(const std::string& key) {
    taken_.insert(key);
    return node_[key];
  }

  bool Has(const std::string& key) const { return static_cast<bool>(node_[key]); }

  // Reads a scalar of type T into `out` if the key is present.
  template <class T>
  void Read(const std::string& key, T& out) {
    const YAML::Node value = Take(key);
    if (!value) return;
    if (!value.IsScalar()) Fail(KeyPath(key), value, "expected a single value");
    try {
      out = value.as<T>();
    } catch (const YAML::Exception&) {
      Fail(KeyPath(key), value,
           std::string("expected ") + TypeName<T>() + ", got '" + value.Scalar() + "'");
    }
  }

  // Reads a number and checks it lies in [low, high].
  void ReadNumber(const std::string& key, double& out, double low, double high) {
    Read(key, out);
    const YAML::Node value = node_[key];
    if (value && (!std::isfinite(out) || out < low || out > high)) {
      std::ostringstream message;
      message << "must be between " << low << " and " << high << ", got " << value.Scalar();
      Fail(KeyPath(key), value, message.str());
    }
  }

  void ReadInt(const std::string& key, int& out, int low, int high) {
    Read(key, out);
    const YAML::Node value = node_[key];
    if (value && (out < low || out > high)) {
      std::ostringstream message;
      message << "must be an integer between " << low << " and " << high;
      Fail(KeyPath(key), value, message.str());
    }
  }

  // Reads [x, y, z] in metres.
  void ReadVec3(const std::string& key, core::Vec3& out) {
    const YAML::Node value = Take(key);
    if (!value) return;
    if (!value.IsSequence() || value.size() != 3) {
      Fail(KeyPath(key), value, "expected a list of three numbers [x, y, z]");
    }
    double xyz[3];
    for (std::size_t i = 0; i < 3; ++i) {
      try {
        xyz[i] = value[i].as<double>();
      } catch (const YAML::Exception&) {
        Fail(KeyPath(key), value[i], "expected a number, got '" + value[i].Scalar() + "'");
      }
      if (!std::isfinite(xyz[i]) || std::abs(xyz[i]) > 1000.0) {
        Fail(KeyPath(key), value[i], "coordinates must be finite and within 1000 m");
      }
    }
    out = {xyz[0], xyz[1], xyz[2]};
  }

  // Reads one of `choices` (a string) and returns its index, or -1 if absent.
  int ReadChoice(const std::string& key, const std::vector<std::string>& choices) {
    std::string text;
    const YAML::Node value = node_[key];
    Read(key, text);
    if (!value) return -1;
    for (std::size_t i = 0; i < choices.size(); ++i) {
      if (choices[i] == text) return static_cast<int>(i);
    }
    std::string allowed;
    for (const std::string& choice : choices) allowed += (allowed.empty() ? "" : ", ") + choice;
    Fail(KeyPath(key), value, "must be one of: " + allowed + "; got '" + text + "'");
  }

  // A nested mapping, or nullopt.
  std::optional<MapReader> Child(const std::string& key) {
    const YAML::Node value = Take(key);
    if (!value) return std::nullopt;
    return MapReader(value, KeyPath(key), file_);
  }

  // Every key not taken is an error.
  void RejectUnknown() const {
    for (const auto& entry : node_) {
      const std::string key = entry.first.Scalar();
      if (!taken_.count(key)) {
        Fail(KeyPath(key), entry.first, "unknown key (see scenarios/README.md for the keys)");
      }
    }
  }

  const YAML::Node& node() const { return node_; }
  const std::string& file() const { return file_; }

 private:
  template <class T>
  static const char* TypeName() {
    if constexpr (std::is_same_v<T, bool>) return "true or false";
    if constexpr (std::is_integral_v<T>) return "an integer";
    if constexpr (std::is_floating_point_v<T>) return "a number";
    return "a string";
  }

  YAML::Node node_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> taken_;
};

void ReadEndpoint(MapReader& map, const std::string& key, core::Endpoint& out,
                  bool allow_any_port = false) {
  std::string text;
  const YAML::Node value = map.node()[key];
  map.Read(key, text);
  if (!value) return;
  const auto endpoint = core::Endpoint::Parse(text, allow_any_port);
  if (!endpoint) map.Fail(map.KeyPath(key), value, "expected \"address:port\", got '" + text + "'");
  out = *endpoint;
}

void ReadClock(MapReader& map, netsim::ClockConfig& clock) {
  map.ReadNumber("offset_ms", clock.offset_ms, -1e7, 1e7);
  map.ReadNumber("drift_ppm", clock.drift_ppm, -1000.0, 1000.0);
  map.ReadNumber("read_granularity_us", clock.read_granularity_us, 0.0, 100000.0);
  map.ReadNumber("wakeup_latency_us_mean", clock.wakeup_latency_us_mean, 0.0, 1e6);
  map.ReadNumber("wakeup_latency_us_std", clock.wakeup_latency_us_std, 0.0, 1e6);
  map.ReadNumber("timer_tick_us", clock.timer_tick_us, 0.0, 1e6);
  map.ReadNumber("stall_pct", clock.stall_pct, 0.0, 100.0);
  map.ReadNumber("stall_ms_mean", clock.stall_ms_mean, 0.0, 10000.0);
  map.ReadNumber("stall_ms_std", clock.stall_ms_std, 0.0, 10000.0);
  map.RejectUnknown();
}

void ReadIntrinsics(MapReader& map, core::CameraIntrinsics& k) {
  map.ReadInt("width_px", k.width_px, 16, 4096);
  map.ReadInt("height_px", k.height_px, 16, 4096);
  map.ReadNumber("fx_px", k.fx_px, 1.0, 1e5);
  map.ReadNumber("fy_px", k.fy_px, 1.0, 1e5);
  map.ReadNumber("cx_px", k.cx_px, 0.0, 4096.0);
  map.ReadNumber("cy_px", k.cy_px, 0.0, 4096.0);
  map.RejectUnknown();
}

SensorSetup ReadSensor(MapReader& map) {
  SensorSetup sensor;
  map.Read("name", sensor.placement.name);
  if (sensor.placement.name.empty())
    map.Fail(map.KeyPath("name"), map.node(), "every sensor needs a name");
  if (!map.Has("position_m"))
    map.Fail(map.KeyPath("position_m"), map.node(), "every sensor needs a position");
  map.ReadVec3("position_m", sensor.placement.p_WC_m);
  map.ReadNumber("yaw_deg", sensor.placement.yaw_deg, -360.0, 720.0);
  map.ReadNumber("pitch_deg", sensor.placement.pitch_deg, -89.0, 89.0);
  map.ReadNumber("roll_deg", sensor.placement.roll_deg, -180.0, 180.0);
  if (auto error = map.Child("mounting_error")) {
    MountingError& e = sensor.mounting_error;
    error->ReadVec3("position_m", e.position_m);
    error->ReadNumber("yaw_deg", e.yaw_deg, -45.0, 45.0);
    error->ReadNumber("pitch_deg", e.pitch_deg, -45.0, 45.0);
    error->ReadNumber("roll_deg", e.roll_deg, -45.0, 45.0);
    error->RejectUnknown();
  }
  if (auto k = map.Child("intrinsics")) ReadIntrinsics(*k, sensor.placement.intrinsics);
  if (auto clock = map.Child("clock")) ReadClock(*clock, sensor.host_clock);
  if (auto device = map.Child("device")) {
    device->ReadNumber("frame_period_ms", sensor.device.frame_period_ms, 1.0, 1000.0);
    sensor.frame_phase_from_seed = !device->Has("frame_phase_ms");
    device->ReadNumber("frame_phase_ms", sensor.device.frame_phase_ms, 0.0, 1000.0);
    device->ReadNumber("drift_ppm", sensor.device.device_drift_ppm, -1000.0, 1000.0);
    device->ReadNumber("clock_offset_s", sensor.device.device_clock_offset_s, 0.0, 1e6);
    device->ReadNumber("transfer_latency_ms", sensor.device.transfer_latency_ms, 0.0, 1000.0);
    device->RejectUnknown();
  }
  ReadEndpoint(map, "address", sensor.address, /*allow_any_port=*/true);
  map.RejectUnknown();
  return sensor;
}

void ReadScene(MapReader& map, sim::SceneConfig& scene) {
  const int kind = map.ReadChoice("kind", {"walk", "static_board"});
  if (kind == 1) scene.kind = sim::SceneConfig::Kind::kStaticBoard;
  if (auto walk = map.Child("walk")) {
    sim::WalkConfig& w = scene.walk;
    walk->Read("clip", w.clip_path);
    walk->ReadNumber("subject_height_m", w.subject_height_m, 1.0, 2.3);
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
        if (count == 0 || std::abs(count) > 100) {
          walk->Fail(walk->KeyPath("script_steps"), step,
                     "a step count must be non-zero and within +/-100");
        }
        w.script_steps.push_back(count);
      }
    }
    walk->Read("repeat_script", w.repeat_script);
    walk->ReadNumber("turn_duration_s", w.turn_duration_s, 0.0, 10.0);
    walk->ReadNumber("start_offset_s", w.start_offset_s, 0.0, 3600.0);
    walk->Read("fit_script_to_line", w.fit_script_to_line);
    walk->RejectUnknown();
  }
  if (auto board = map.Child("board")) {
    sim::BoardConfig& b = scene.board;
    board->ReadVec3("center_m", b.p_W_center_m);
    board->ReadNumber("width_m", b.width_m, 0.05, 5.0);
    board->ReadNumber("height_m", b.height_m, 0.05, 5.0);
    board->ReadNumber("thickness_m", b.thickness_m, 0.001, 0.5);
    board->ReadNumber("yaw_deg", b.yaw_deg, -360.0, 360.0);
    board->RejectUnknown();
  }
  map.RejectUnknown();
}

// A copy of `node` without source marks, so that messages about it carry no line of the file.
YAML::Node WithoutMarks(const YAML::Node& node) {
  if (node.IsScalar()) return YAML::Node(node.Scalar());
  if (node.IsSequence()) {
    YAML::Node copy(YAML::NodeType::Sequence);
    for (const YAML::Node& item : node) copy.push_back(WithoutMarks(item));
    return copy;
  }
  if (node.IsMap()) {
    YAML::Node copy(YAML::NodeType::Map);
    for (const auto& entry : node) copy[entry.first.Scalar()] = WithoutMarks(entry.second);
    return copy;
  }
  return YAML::Node(YAML::NodeType::Null);
}

// Applies one "path=value" override to the YAML tree: map keys by name (added when missing),
// list entries by [index] (which must exist). The value is parsed as YAML. Errors name the
// override (key "--set").
void ApplyOverride(YAML::Node& root, const std::string& assignment, const std::string& file) {
  const auto fail = [&](const std::string& message) {
    throw ScenarioError(file, 0, "--set " + assignment, message);
  };
  const std::size_t equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0) fail("expected PATH=VALUE");
  const std::string path = assignment.substr(0, equals);
  YAML::Node value;
  try {
    value = WithoutMarks(YAML::Load(assignment.substr(equals + 1)));
  } catch (const YAML::ParserException& e) {
    fail("the value is not valid YAML: " + e.msg);
  }
  // The path's steps: "a.b[2].c" -> a, b, [2], c.
  struct Step {
    std::string key;
    long index = -1;  // >= 0: a list entry
  };
  std::vector<Step> steps;
  std::size_t at = 0;
  while (at < path.size()) {
    if (path[at] == '.') {
      if (at == 0 || at + 1 == path.size() || path[at + 1] == '.') fail("empty step in the path");
      ++at;
      continue;
    }
    if (path[at] == '[') {
      const std::size_t close = path.find(']', at);
      const std::string digits =
          path.substr(at + 1, close == std::string::npos ? 0 : close - at - 1);
      if (close == std::string::npos || digits.empty() ||
          digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 6) {
        fail("expected [N] with a list index N");
      }
      steps.push_back({"", std::stol(digits)});
      at = close + 1;
      continue;
    }
    const std::size_t end = path.find_first_of(".[", at);
    steps.push_back({path.substr(at, end == std::string::npos ? std::string::npos : end - at)});
    at = end == std::string::npos ? path.size() : end;
  }
  if (steps.empty() || steps.front().index >= 0) fail("the path must start with a key");
  // Walk to the parent of the last step (Node::reset rebinds; assignment would overwrite).
  YAML::Node node;
  node.reset(root);
  std::string walked;
  for (std::size_t i = 0; i + 1 < steps.size(); ++i) {
    const Step& step = steps[i];
    walked += step.index >= 0 ? "[" + std::to_string(step.index) + "]"
                              : (walked.empty() ? "" : ".") + step.key;
    if (step.index >= 0) {
      if (!node.IsSequence() || static_cast<std::size_t>(step.index) >= node.size()) {
        fail("'" + walked + "': no such list entry");
      }
      YAML::Node child = node[static_cast<std::size_t>(step.index)];
      node.reset(child);
    } else {
      if (!node.IsMap() && !node.IsNull()) fail("'" + walked + "' is not a mapping");
      if (!node[step.key]) node[step.key] = YAML::Node(YAML::NodeType::Map);
      YAML::Node child = node[step.key];
      node.reset(child);
    }
  }
  const Step& last = steps.back();
  if (last.index >= 0) {
    if (!node.IsSequence() || static_cast<std::size_t>(last.index) >= node.size()) {
      fail("no such list entry");
    }
    node[static_cast<std::size_t>(last.index)] = value;
  } else {
    if (!node.IsMap() && !node.IsNull()) fail("'" + walked + "' is not a mapping");
    node[last.key] = value;
  }
}

void ReadChecks(MapReader& map, std::vector<Check>& checks) {
  const YAML::Node list = map.Take("checks");
  if (!list) return;
  if (!list.IsSequence()) map.Fail("checks", list, "expected a list of checks");
  for (std::size_t i = 0; i < list.size(); ++i) {
    MapReader item(list[i], "checks[" + std::to_string(i) + "]", map.file());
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
    item.RejectUnknown();
    checks.push_back(check);
  }
}

}  // namespace

ScenarioError::ScenarioError(const std::string& file, int line, const std::string& key,
                             const std::string& message)
    : std::runtime_error(FormatError(file, line, key, message)),
      file_(file),
      line_(line),
      key_(key),
      message_(message) {}

rig::SensorPlacement SensorSetup::TruePlacement() const {
  rig::SensorPlacement true_placement = placement;
  true_placement.p_WC_m = placement.p_WC_m + mounting_error.position_m;
  true_placement.yaw_deg += mounting_error.yaw_deg;
  true_placement.pitch_deg += mounting_error.pitch_deg;
  true_placement.roll_deg += mounting_error.roll_deg;
  return true_placement;
}

rig::RigGeometry Scenario::Geometry() const {
  rig::RigGeometry geometry;
  for (const SensorSetup& sensor : sensors) geometry.sensors.push_back(sensor.placement);
  geometry.point_side = point_side;
  return geometry;
}

rig::ServerConfig Scenario::ServerConfig(const core::Endpoint& listen) const {
  rig::ServerConfig config;
  config.listen = listen;
  config.geometry = Geometry();
  config.schedule = schedule;
  return config;
}

rig::ClientConfig Scenario::ClientConfig(int index, const core::Endpoint& server) const {
  rig::ClientConfig config;
  config.sensor_name = sensors.at(static_cast<std::size_t>(index)).placement.name;
  config.sensor_index = index;
  config.client_count = static_cast<int>(sensors.size());
  config.server = server;
  config.schedule = schedule;
  config.sync = sync;
  config.measurement = measurement;
  return config;
}

namespace {

// Reads a parsed scenario tree (the file with its overrides applied) strictly.
Scenario ReadScenarioTree(const YAML::Node& root, const std::string& source_name) {
  Scenario scenario;
  scenario.source_path = source_name;
  MapReader top(root, "", source_name);

  // Identity and run length.
  top.Read("name", scenario.name);
  top.Read("description", scenario.description);
  top.Read("seed", scenario.seed);
  top.ReadNumber("duration_s", scenario.duration_s, 0.1, 3600.0);

  // The rig.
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
    MapReader sensor(sensor_list[i], "rig.sensors[" + std::to_string(i) + "]", source_name);
    scenario.sensors.push_back(ReadSensor(sensor));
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

  // The server and the network.
  if (auto server = top.Child("server")) {
    ReadEndpoint(*server, "address", scenario.server_address);
    if (auto clock = server->Child("clock")) ReadClock(*clock, scenario.server_clock);
    server->RejectUnknown();
  }
  if (auto network = top.Child("network")) {
    if (auto link = network->Child("link")) {
      link->ReadNumber("delay_ms_mean", scenario.link.delay_ms_mean, 0.0, 10000.0);
      link->ReadNumber("delay_ms_jitter", scenario.link.delay_ms_jitter, 0.0, 10000.0);
      link->ReadNumber("loss_pct", scenario.link.loss_pct, 0.0, 100.0);
      link->RejectUnknown();
    }
    network->RejectUnknown();
  }

  // The production rig's parameters.
  if (auto schedule = top.Child("schedule")) {
    schedule->ReadNumber("slot_ms", scenario.schedule.slot_ms, 1.0, 1000.0);
    schedule->ReadInt("fusion_slots", scenario.schedule.fusion_slots, 0, 16);
    schedule->RejectUnknown();
  }
  if (auto sync = top.Child("sync")) {
    sync->ReadInt("burst_count", scenario.sync.burst_count, 1, 64);
    sync->ReadNumber("burst_interval_ms", scenario.sync.burst_interval_ms, 1.0, 10000.0);
    sync->ReadNumber("poll_interval_s", scenario.sync.poll_interval_s, 0.01, 3600.0);
    sync->ReadInt("window_size", scenario.sync.window_size, 1, 1024);
    sync->RejectUnknown();
  }
  if (auto measurement = top.Child("measurement")) {
    measurement->ReadInt("patch_px", scenario.measurement.patch_px, 1, 200);
    const int source = measurement->ReadChoice("depth_source", {"depth_patch", "tracker_joint"});
    if (source == 1) {
      scenario.measurement.depth_source = rig::MeasurementConfig::DepthSource::kTrackerJoint;
    }
    measurement->RejectUnknown();
  }

  // The simulated world.
  if (auto scene = top.Child("scene")) {
    scenario.scene_line = scene->Line(scene->node());
    ReadScene(*scene, scenario.scene);
  }
  if (auto model = top.Child("sensor_model")) {
    model->Read("depth_noise", scenario.depth_noise.enabled);
    const int tracker = model->ReadChoice("tracker", {"occlusion", "ideal"});
    if (tracker == 1) scenario.tracker.mode = sim::TrackerConfig::Mode::kIdeal;
    model->ReadNumber("occlusion_margin_m", scenario.tracker.occlusion_margin_m, 0.0, 5.0);
    model->RejectUnknown();
  }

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

  // Every metric a check or reference names must be one a run of this scenario can have.
  const nlohmann::json schema = ResultsSchema(scenario);
  for (std::size_t i = 0; i < scenario.checks.size(); ++i) {
    const Check& check = scenario.checks[i];
    const std::string problem = UnknownMetricProblem(schema, check.metric);
    if (!problem.empty()) {
      throw ScenarioError(source_name, check.line, "checks[" + std::to_string(i) + "].metric",
                          problem);
    }
  }
  for (const ReferenceFigure& reference : scenario.reference) {
    const std::string problem = UnknownMetricProblem(schema, reference.metric);
    if (!problem.empty()) {
      throw ScenarioError(source_name, reference.line, "reference." + reference.metric, problem);
    }
  }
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
