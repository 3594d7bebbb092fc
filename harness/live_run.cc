#include "harness/live_run.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "core/os/poll_event_loop.h"
#include "core/os/steady_clock.h"
#include "core/os/udp_transport.h"
#include "harness/results.h"
#include "harness/run_recorder.h"
#include "harness/simulation_run.h"
#include "harness/summary.h"
#include "rig/client.h"
#include "rig/server.h"
#include "sim/depth_renderer.h"
#include "sim/simulated_sensor.h"
#include "sim/world.h"

namespace trigait::harness {
namespace {

// A steady clock that reads 0 when the process starts: the simulated world's true time.
class ProcessClock : public core::Clock {
 public:
  explicit ProcessClock(const core::Clock& base) : base_(base), start_ns_(base.NowNs()) {}
  core::TimeNs NowNs() const override { return base_.NowNs() - start_ns_; }

 private:
  const core::Clock& base_;
  core::TimeNs start_ns_;
};

}  // namespace

int RunLiveServer(const Scenario& scenario, const LiveServerOptions& options) {
  const core::os::SteadyClock clock = core::os::SteadyClock::RealtimeAligned(
      std::llround(options.clock_offset_ms * 1e6), options.clock_drift_ppm);
  core::os::PollEventLoop loop(clock);
  loop.EnableSignalStop();
  const core::Endpoint listen = options.listen.value_or(scenario.server_address);
  // A 1 MiB receive buffer: bursts of datagrams must not overflow the default one.
  core::os::UdpTransport transport(loop, listen, 1 << 20);

  // Every estimate and reception goes to its file as it is made (no truth in a real run).
  // The scene's joints (what the sensors track), so that trajectories.trc has their markers and
  // the gait its tracks.
  RunOutput output = StartOutput(scenario);
  output.tracked_joints = sim::World::TrackedPointsOf(scenario.scene);
  RunRecorder recorder(output.sensor_names, output.tracked_joints, options.out_dir);
  recorder.ConfigureTrc("filtered", 1000.0 / output.designed_interval_ms);
  rig::RigServer server(scenario.ServerConfig(transport.local_endpoint()), loop, transport);
  server.on_estimate = [&](const rig::FusedEstimate& estimate) {
    recorder.AddEstimate(estimate, nullptr);
  };
  server.on_reception = [&](const rig::ReceptionRecord& record) { recorder.AddReception(record); };
  server.Start();
  std::cout << "trigait server listening on " << transport.local_endpoint().ToString() << " for "
            << options.duration_s << " s" << std::endl;
  const core::TimeNs start_ns = clock.NowNs();
  loop.RunUntil(start_ns + core::SecondsToNs(options.duration_s));

  // What the server made, in the results format: the files are closed first, then
  // results.json says what they hold.
  server.Stop();
  recorder.Finish();
  output.simulated_s = core::NsToSeconds(clock.NowNs() - start_ns);
  output.wall_s = output.simulated_s;
  output.interrupted = loop.stopped_by_signal() != 0;
  output.metrics = recorder.metrics();
  CollectServerOutput(server, output);
  nlohmann::json results = BuildResults(output);
  results["mode"] = "live";
  WriteFileAtomically(options.out_dir + "/results.json", results.dump(2) + "\n");
  std::cout << SummaryTable(results, {}) << "results: " << options.out_dir
            << "/results.json, trajectories.csv, timing.csv" << std::endl;
  // Rows that could not be written fail the run (exit 1), like a failed check.
  if (output.metrics.lost_row_total() > 0) {
    std::cerr << "error: " << output.metrics.lost_row_total()
              << " rows could not be written (see results.json: files)" << std::endl;
    return 1;
  }
  return 0;
}

int RunLiveClient(const Scenario& scenario, const LiveClientOptions& options) {
  // Which sensor this process is.
  int index = -1;
  for (std::size_t i = 0; i < scenario.sensors.size(); ++i) {
    if (scenario.sensors[i].placement.name == options.sensor_name) index = static_cast<int>(i);
  }
  if (index < 0) {
    std::cerr << "error: " << scenario.source_path << ": no sensor named '" << options.sensor_name
              << "' in rig.sensors" << std::endl;
    return 2;
  }
  const SensorSetup& setup = scenario.sensors[static_cast<std::size_t>(index)];

  const core::os::SteadyClock clock = core::os::SteadyClock::RealtimeAligned();
  core::os::PollEventLoop loop(clock);
  loop.EnableSignalStop();
  core::os::UdpTransport transport(loop, options.bind.value_or(setup.address));

  // The simulated Kinect, rendered in real time on this process's clock.
  ProcessClock world_clock(clock);
  const std::unique_ptr<sim::World> world_storage = BuildWorld(scenario);
  sim::World& world = *world_storage;
  sim::DepthRenderer renderer(world, setup.placement.intrinsics.width_px,
                              setup.placement.intrinsics.height_px);
  const std::uint64_t sensor_seed = core::Fnv1a64(setup.placement.name, scenario.seed);
  sim::SimulatedSensor sensor(
      world, renderer, setup.TruePlacement(), setup.device, scenario.depth_noise, scenario.tracker,
      world_clock, clock, sensor_seed,
      sim::TrackerErrorModel(scenario.tracker_errors, scenario.seed, sensor_seed));
  sensor.SetInterference(InterferenceOn(scenario, index));

  rig::ClientConfig config =
      scenario.ClientConfig(index, options.server.value_or(scenario.server_address));
  if (options.sync_server) config.sync_server = *options.sync_server;
  rig::RigClient client(config, loop, transport, sensor);
  client.Start();
  std::cout << "trigait client " << setup.placement.name << " on "
            << transport.local_endpoint().ToString() << " -> " << config.server.ToString()
            << (config.sync_server.host.empty()
                    ? ""
                    : ", clock synced to " + config.sync_server.ToString())
            << std::endl;
  if (options.duration_s) {
    loop.RunUntil(clock.NowNs() + core::SecondsToNs(*options.duration_s));
  } else {
    loop.Run();
  }
  client.Stop();
  const rig::RigClient::Stats stats = client.stats();
  std::cout << "client " << setup.placement.name << ": sent " << stats.sent << " measurements, "
            << stats.sync_responses << " sync replies, " << sensor.frames_rendered()
            << " frames rendered; " << stats.sync_requests << " sync requests, rejected "
            << stats.rejected_unauthenticated << " unauthenticated, " << stats.rejected_replayed
            << " replayed" << std::endl;
  return 0;
}

}  // namespace trigait::harness
