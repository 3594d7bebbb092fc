#pragma once
// A scenario: one reproducible experiment (rig geometry, clocks, network, the simulated world,
// the run's length and its pass/fail checks). Plain configuration, every field defaulted; the
// run state lives elsewhere. Loaded from YAML by LoadScenario (scenarios/README.md lists every
// key).
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "netsim/network.h"
#include "rig/client.h"
#include "rig/geometry_check.h"
#include "rig/rig_geometry.h"
#include "rig/server.h"
#include "sim/simulated_sensor.h"
#include "sim/world.h"

namespace trigait::harness {

/// One sensor's PC and device, beyond its placement.
/// How a real sensor's pose differs from its calibration (what the rig's server is told).
struct MountingError {
  core::Vec3 position_m;  ///< added to the calibrated position
  double yaw_deg = 0.0;   ///< added to the calibrated heading
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
};

struct SensorSetup {
  /// The calibration: the pose the rig's server is given (and, without a mounting error, the
  /// pose of the simulated sensor).
  core::SensorPlacement placement;
  MountingError mounting_error;
  /// Where the simulated sensor really is: the calibration plus the mounting error.
  core::SensorPlacement TruePlacement() const;
  netsim::ClockConfig host_clock;          ///< the client PC's clock
  sim::SensorTimingConfig device;          ///< the Kinect's frame timing
  core::Endpoint address{"127.0.0.1", 0};  ///< real runs: the client's UDP address (0 = any)
  /// When the scenario gives no frame phase, the run draws one from its seed (free-running
  /// Kinects start at unrelated instants).
  bool frame_phase_from_seed = true;
};

/// A check on a run's results: the number at `metric` (a dotted path into results.json, e.g.
/// "accuracy.trilateration.rmse_mm"; "fused.min" is the smallest per-joint count) must lie in
/// [min, max].
struct Check {
  std::string name;
  std::string metric;
  double min = -1e300;
  double max = 1e300;
  int line = 0;  ///< where the check is in the scenario file (1-based), for messages
};

/// A fault injected into a simulated run at given times (the scenario's `faults:` list;
/// docs/reliability.md says what the rig must do under each).
struct FaultSpec {
  enum class Kind {
    kPartition,      ///< the host's links drop everything (netsim::LinkFault)
    kBurstLoss,      ///< Gilbert-Elliott loss on the host's links (or every link)
    kDuplicate,      ///< datagrams arrive twice
    kReorder,        ///< datagrams held back, overtaken by later ones
    kBandwidth,      ///< a rate limit with a bounded queue
    kClockStep,      ///< the host's clock is set step_ms ahead (negative: back), at start_s
    kFrequencyJump,  ///< the host's clock runs drift_ppm fast from start_s on
    kClientCrash,   ///< the sensor's client process dies at start_s (state lost), restarts at end_s
    kSensorOutage,  ///< the sensor delivers no frames in [start_s, end_s)
    kTamper,        ///< one bit of tamper_pct % of the host's datagrams flipped in transit
    kReplay,        ///< replay_pct % of the host's datagrams sent again replay_delay_ms later
    kSpoof,         ///< an attacker sends measurements in the host's (a sensor's) name
    kSyncFlood,     ///< an attacker sends NTP requests to the server at rate_hz
  };
  Kind kind = Kind::kPartition;
  /// A sensor's name, or "server" (the server's host); empty: every link (the network kinds).
  std::string host;
  double start_s = 0.0;
  /// When it ends; the instantaneous kinds (clock_step, frequency_jump): start_s.
  double end_s = 0.0;
  /// The network kinds' parameters (times and host are taken from above).
  netsim::LinkFault link;
  double step_ms = 0.0;
  double drift_ppm = 0.0;
  /// kSpoof, kSyncFlood: the attacker's datagrams per second.
  double rate_hz = 100.0;
  int line = 0;  ///< where it is in the scenario file (1-based), for messages

  bool IsNetworkFault() const {
    return kind <= Kind::kBandwidth || kind == Kind::kTamper || kind == Kind::kReplay;
  }
  bool IsAttack() const { return kind == Kind::kSpoof || kind == Kind::kSyncFlood; }
  bool IsInstantaneous() const { return kind == Kind::kClockStep || kind == Kind::kFrequencyJump; }
};

/// "partition", "burst_loss", "duplicate", "reorder", "bandwidth", "clock_step",
/// "frequency_jump", "client_crash", "sensor_outage".
const char* FaultKindName(FaultSpec::Kind kind);

/// A figure from elsewhere (the paper) to print beside the run's value of the same metric.
struct ReferenceFigure {
  std::string metric;
  double figure = 0.0;
  int line = 0;  ///< where it is in the scenario file (1-based), for messages
};

struct Scenario {
  std::string name = "unnamed";
  std::string description;
  std::string source_path;
  std::uint64_t seed = 1;
  double duration_s = 10.0;

  std::vector<SensorSetup> sensors;
  rig::PointSide point_side = rig::PointSide::kBelowPlane;
  /// How far the calibrated sensors may be off one horizontal plane: 1 mm for taped positions,
  /// rig::kCalibratedPlaneToleranceM with rig.calibration (measured heights).
  double plane_tolerance_m = rig::kPlaneToleranceM;
  /// rig.calibration: the calibration file the rig's poses come from ("" : the file's own).
  std::string calibration_file;

  netsim::ClockConfig server_clock;
  /// After a fused cycle, in pct percent of cycles, the server's loop is busy for a time
  /// uniform in [min, max] ms: the paper's server wrote its output file after fusing, which
  /// "delayed frames by 2-7 ms" now and then (a buffered write blocks when it flushes). 0, 0:
  /// never.
  double server_output_write_ms_min = 0.0;
  double server_output_write_ms_max = 0.0;
  double server_output_write_pct = 100.0;
  core::Endpoint server_address{"127.0.0.1", 7600};
  netsim::LinkConfig link;

  rig::ScheduleConfig schedule;
  rig::ClockSyncConfig sync;
  rig::MeasurementConfig measurement;
  rig::MultiviewModel multiview;        ///< fusion.multiview: the server's view error model
  fusion::TrackingFilterConfig filter;  ///< fusion.filter: the "filtered" method's filter
  /// fusion.rate: `cycle` (the paper: one output per cycle of the schedule's slots) or `frame`
  /// (one per frame of the sensors: the cycle is set to their frame period, the slots share it).
  enum class FusionRate { kCycle, kFrame };
  FusionRate fusion_rate = FusionRate::kCycle;

  sim::SceneConfig scene;
  int scene_line = 0;  ///< where `scene` is in the file (1-based; 0 if absent), for messages
  sim::DepthNoiseConfig depth_noise;
  sim::TrackerConfig tracker;
  /// The SDK tracker's errors on top of the exact joints (sensor_model.tracker_errors; off
  /// unless the section is given).
  sim::TrackerErrorConfig tracker_errors;

  /// Faults injected in the run, in the file's order.
  std::vector<FaultSpec> faults;
  /// security: the rig's key (rig/datagram_auth.h), from `key_file` (live runs: a file only
  /// its owner can read) or, with `authenticate: true`, made from the seed (simulation: the
  /// key's secrecy is not what is simulated). None: plain datagrams.
  std::optional<rig::RigKey> key;
  std::string key_file;

  std::vector<Check> checks;

  /// Figures the experiment is compared with (the paper's), by metric path into results.json
  /// ("accuracy.trilateration.rmse_mm" -> 12.20); printed next to the measured values.
  std::vector<ReferenceFigure> reference;

  /// The rig geometry the server is calibrated with.
  rig::RigGeometry Geometry() const;
  /// The server's configuration, listening at `listen`.
  rig::ServerConfig ServerConfig(const core::Endpoint& listen) const;
  /// The client configuration of sensor `index`, sending to `server`.
  rig::ClientConfig ClientConfig(int index, const core::Endpoint& server) const;
};

/// A scenario file that cannot be used: names the file, the line (1-based, 0 if unknown) and
/// the key.
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(const std::string& file, int line, const std::string& key,
                const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
  std::string message_;
};

/// Reads and validates a scenario file. Unknown keys, wrong types, out-of-range values and
/// impossible rig geometries are ScenarioErrors. Each of `overrides` ("path=value", e.g.
/// "rig.sensors[0].pitch_deg=-20" or "sensor_model.depth_noise=false"; the value is YAML)
/// replaces or adds one value before the file is read, so it is checked like the file.
Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides = {});

/// Parses scenario text (`source_name` is used in messages), with `overrides` as above.
Scenario ParseScenario(const std::string& yaml_text, const std::string& source_name,
                       const std::vector<std::string>& overrides = {});

}  // namespace trigait::harness
