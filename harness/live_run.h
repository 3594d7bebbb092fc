#pragma once
// Real-time runs of the production rig as separate processes over real UDP sockets, on the
// OS clock (steady, aligned to the realtime clock at start: the server's NTP answers carry the
// time of day, and a client may sync to any NTP server): `trigait server` and `trigait client`. The
// client still uses the simulated sensor driver (rendered in real time) until real drivers land.
#include <optional>
#include <string>

#include "harness/scenario.h"

namespace trigait::harness {

struct LiveServerOptions {
  std::string out_dir;
  double duration_s = 10.0;
  std::optional<core::Endpoint> listen;  ///< overrides the scenario's server address
  /// Injected into the server's clock (tests: the time its NTP answers give).
  double clock_offset_ms = 0.0;
  double clock_drift_ppm = 0.0;
};

/// Runs the server for `duration_s` of real time (or until SIGINT/SIGTERM), then writes
/// out_dir/results.json with the fused positions it made. Returns the process exit status.
int RunLiveServer(const Scenario& scenario, const LiveServerOptions& options);

struct LiveClientOptions {
  std::string sensor_name;
  std::optional<core::Endpoint> server;  ///< overrides the scenario's server address
  std::optional<core::Endpoint> bind;    ///< overrides the sensor's own address
  /// The NTP server the clock syncs to (none: the rig's server).
  std::optional<core::Endpoint> sync_server;
  std::optional<double> duration_s;  ///< run until a signal if absent
};

/// Runs one sensor's client against the simulated driver in real time.
int RunLiveClient(const Scenario& scenario, const LiveClientOptions& options);

}  // namespace trigait::harness
