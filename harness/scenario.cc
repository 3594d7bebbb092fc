#include "harness/scenario.h"

#include <sstream>

namespace trigait::harness {

const char* FaultKindName(FaultSpec::Kind kind) {
  switch (kind) {
    case FaultSpec::Kind::kPartition:
      return "partition";
    case FaultSpec::Kind::kBurstLoss:
      return "burst_loss";
    case FaultSpec::Kind::kDuplicate:
      return "duplicate";
    case FaultSpec::Kind::kReorder:
      return "reorder";
    case FaultSpec::Kind::kBandwidth:
      return "bandwidth";
    case FaultSpec::Kind::kClockStep:
      return "clock_step";
    case FaultSpec::Kind::kFrequencyJump:
      return "frequency_jump";
    case FaultSpec::Kind::kClientCrash:
      return "client_crash";
    case FaultSpec::Kind::kSensorOutage:
      return "sensor_outage";
    case FaultSpec::Kind::kTamper:
      return "tamper";
    case FaultSpec::Kind::kReplay:
      return "replay";
    case FaultSpec::Kind::kSpoof:
      return "spoof";
    case FaultSpec::Kind::kSyncFlood:
      return "sync_flood";
  }
  return "unknown";
}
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

}  // namespace

ScenarioError::ScenarioError(const std::string& file, int line, const std::string& key,
                             const std::string& message)
    : std::runtime_error(FormatError(file, line, key, message)),
      file_(file),
      line_(line),
      key_(key),
      message_(message) {}

core::SensorPlacement SensorSetup::TruePlacement() const {
  core::SensorPlacement true_placement = placement;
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
  geometry.plane_tolerance_m = plane_tolerance_m;
  return geometry;
}

rig::ServerConfig Scenario::ServerConfig(const core::Endpoint& listen) const {
  rig::ServerConfig config;
  config.listen = listen;
  config.geometry = Geometry();
  config.schedule = schedule;
  config.multiview = multiview;
  config.filter = filter;
  config.key = key;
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
  config.key = key;
  return config;
}

}  // namespace trigait::harness
