#include "harness/simulation_run.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>

#include "core/random.h"
#include "harness/frame_writer.h"
#include "netsim/network.h"
#include "netsim/simulator.h"
#include "rig/client.h"
#include "rig/os/fusion_thread.h"
#include "sim/depth_renderer.h"
#include "sim/simulated_sensor.h"
#include "sim/world.h"

namespace trigait::harness {
namespace {

constexpr char kServerHostName[] = "server";
constexpr std::uint16_t kClientPort = 7601;

// A client's counts over two lives (a crash and a restart): summed; the time to the first sync
// is the first life's.
rig::RigClient::Stats Combined(const rig::RigClient::Stats& a, const rig::RigClient::Stats& b) {
  rig::RigClient::Stats sum = a;
  sum.sent += b.sent;
  sum.frames_missing += b.frames_missing;
  sum.sync_requests += b.sync_requests;
  sum.sync_responses += b.sync_responses;
  sum.rejected += b.rejected;
  sum.sync_samples_rejected += b.sync_samples_rejected;
  sum.sync_unsynchronized += b.sync_unsynchronized;
  sum.sync_kisses += b.sync_kisses;
  sum.send_failures += b.send_failures;
  sum.late_skipped += b.late_skipped;
  sum.frames_repeated += b.frames_repeated;
  sum.clock_steps += b.clock_steps;
  sum.sends_withheld += b.sends_withheld;
  sum.rejected_unauthenticated += b.rejected_unauthenticated;
  sum.rejected_replayed += b.rejected_replayed;
  if (sum.time_to_sync_ms < 0.0) sum.time_to_sync_ms = b.time_to_sync_ms;
  return sum;
}

}  // namespace

Scenario WithOptions(Scenario scenario, const RunOptions& options) {
  if (options.seed) scenario.seed = *options.seed;
  if (options.duration_s) scenario.duration_s = *options.duration_s;
  return scenario;
}

RunOutput StartOutput(const Scenario& scenario) {
  RunOutput output;
  output.scenario_name = scenario.name;
  output.seed = scenario.seed;
  for (const SensorSetup& sensor : scenario.sensors) {
    output.sensor_names.push_back(sensor.placement.name);
    output.sensor_placements.push_back(sensor.placement);
  }
  output.scene = scenario.scene;
  output.designed_interval_ms = core::NsToMs(
      rig::Schedule(scenario.schedule, static_cast<int>(scenario.sensors.size())).cycle_ns());
  // The subject's offsets depend on the scenario's seed only (not on a sensor).
  if (scenario.tracker_errors.enabled && scenario.tracker_errors.offsets) {
    const sim::TrackerErrorModel model(scenario.tracker_errors, scenario.seed, 0);
    for (const core::JointId joint : sim::World::TrackedPointsOf(scenario.scene)) {
      output.tracker_common_offset_m[joint] = model.CommonOffset(joint);
    }
  }
  return output;
}

void CollectServerOutput(const rig::RigServer& server, RunOutput& output) {
  output.server_stats = server.stats();
  output.failure_counts = server.failure_counts();
  output.state_counts = server.state_counts();
  output.rejected_datagrams = server.rejected_total();
}

std::unique_ptr<sim::World> BuildWorld(const Scenario& scenario) {
  // The scene is input: what stops it from being built is the scenario's error.
  try {
    return std::make_unique<sim::World>(scenario.scene);
  } catch (const std::exception& e) {
    throw ScenarioError(scenario.source_path, scenario.scene_line, "scene", e.what());
  }
}

RunOutput RunSimulation(const Scenario& scenario, const RunControl& control) {
  // The simulated world and one renderer shared by every sensor.
  const std::unique_ptr<sim::World> world = BuildWorld(scenario);
  sim::DepthRenderer renderer(*world, scenario.sensors[0].placement.intrinsics.width_px,
                              scenario.sensors[0].placement.intrinsics.height_px);
  return RunSimulationIn(scenario, *world, renderer, control);
}

sim::Interference InterferenceOn(const Scenario& scenario, int sensor_index) {
  const sim::InterferenceConfig& config = scenario.depth_noise.interference;
  if (!config.enabled) return {};
  const auto& self = scenario.sensors.at(static_cast<std::size_t>(sensor_index));
  std::vector<double> phases;
  for (const SensorSetup& other : scenario.sensors) {
    if (other.placement.name == self.placement.name) continue;
    if (!sim::ViewsOverlap(self.TruePlacement(), other.TruePlacement())) continue;
    // One phase per pair, whichever of the two asks.
    const std::string& a = std::min(self.placement.name, other.placement.name);
    const std::string& b = std::max(self.placement.name, other.placement.name);
    phases.push_back(core::Rng::Derive(scenario.seed, "interference/" + a + "/" + b).Uniform01());
  }
  return sim::Interference(config, std::move(phases));
}

RunOutput RunSimulationIn(const Scenario& scenario, sim::World& world, sim::DepthRenderer& renderer,
                          const RunControl& control) {
  const auto wall_start = std::chrono::steady_clock::now();
  RunOutput output = StartOutput(scenario);
  const int sensor_count = static_cast<int>(scenario.sensors.size());
  if (renderer.width_px() != scenario.sensors[0].placement.intrinsics.width_px ||
      renderer.height_px() != scenario.sensors[0].placement.intrinsics.height_px) {
    throw std::invalid_argument("the renderer's image size is not the sensors'");
  }
  output.tracked_joints = world.tracked_points();
  if (const sim::WalkMotion* walk = world.walk()) {
    output.motion.present = true;
    output.motion.clip = walk->config().clip_path;
    output.motion.cycle = walk->cycle();
    output.motion.path_step_length_m = walk->path_step_length_m();
    output.motion.marker_recording = walk->config().is_marker_recording();
    output.motion.markers = world.marker_report();
  }
  // The geometry preview first: it poses the world at its own times (SetTime is absolute).
  output.geometry_preview = PreviewGeometry(scenario, world);

  // The network: one host for the server, one per sensor PC.
  netsim::Simulator simulator;
  netsim::Network network(simulator, scenario.seed);
  network.SetDefaultLink(scenario.link);
  netsim::Host& server_host = network.AddHost(kServerHostName, scenario.server_clock);

  // The production server. Each estimate is compared with the ground truth as it is made: it
  // says "this point was here at time T on the server's clock", so the truth is taken at the
  // true time the server's clock read T. Estimates and receptions go to the recorder's files.
  // With more than one thread, the server fuses on a thread of its own (the same estimates,
  // handed on in the same order: rig/os/fusion_thread.h).
  rig::FusionRunnerFactory fusion_thread;
  if (control.threads > 1) {
    fusion_thread = [](std::unique_ptr<rig::CycleFusion> fusion) {
      return std::make_unique<rig::os::FusionThread>(std::move(fusion));
    };
  }
  rig::RigServer server(scenario.ServerConfig({kServerHostName, scenario.server_address.port}),
                        server_host.loop(), server_host.OpenTransport(scenario.server_address.port),
                        fusion_thread);
  RunRecorder recorder(output.sensor_names, output.tracked_joints,
                       control.write_rows ? control.out_dir : std::string());
  recorder.ConfigureTrc(control.trc_method, 1000.0 / output.designed_interval_ms);
  // (A cycle's estimates share a few times: the last four conversions are kept, a ring.)
  struct TimeConversion {
    bool valid = false;
    core::TimeNs server_ns = 0;
    core::TimeNs true_ns = 0;
  };
  std::array<TimeConversion, 4> recent_times{};
  std::size_t next_recent = 0;
  server.on_estimate = [&](const rig::FusedEstimate& estimate) {
    const auto recent = std::find_if(recent_times.begin(), recent_times.end(), [&](const auto& c) {
      return c.valid && c.server_ns == estimate.time_ns;
    });
    core::TimeNs true_time_ns = 0;
    if (recent != recent_times.end()) {
      true_time_ns = recent->true_ns;
    } else {
      true_time_ns = server_host.clock().HostToTrue(estimate.time_ns);
      recent_times[next_recent] = {true, estimate.time_ns, true_time_ns};
      next_recent = (next_recent + 1) % recent_times.size();
    }
    const core::Vec3 truth_W_m = world.TruePointAt(estimate.joint, true_time_ns);
    recorder.AddEstimate(estimate, &truth_W_m);
  };
  // The faults' monitor sees every accepted measurement (a cycle's completeness).
  const rig::Schedule server_schedule(scenario.schedule, sensor_count);
  std::optional<FaultMonitor> fault_monitor;
  if (!scenario.faults.empty()) {
    fault_monitor.emplace(scenario.faults, output.sensor_names, [&](core::TimeNs true_ns) {
      return server_schedule.CycleAt(server_host.clock().TrueToHost(true_ns));
    });
  }
  server.on_reception = [&](const rig::ReceptionRecord& record) {
    recorder.AddReception(record);
    if (fault_monitor) fault_monitor->OnReception(record, simulator.now_ns());
  };
  if (control.on_measurement) server.on_measurement = control.on_measurement;

  // --save-frames: every rendered frame to out_dir/frames/<sensor>/.
  std::optional<FrameWriter> frame_writer;
  if (control.save_frames) {
    frame_writer.emplace((control.out_dir.empty() ? std::string(".") : control.out_dir) +
                         "/frames");
  }

  // Workers that make the frames ahead, each with its own world (none with one thread).
  std::optional<sim::FramePool> frame_pool;
  if (control.threads > 1) {
    frame_pool.emplace(scenario.scene, renderer.width_px(), renderer.height_px(),
                       std::min(control.threads, 64) - 1);
  }

  // The sensor PCs: a simulated Kinect each, and the production client.
  std::vector<std::unique_ptr<sim::SimulatedSensor>> sensors;
  std::vector<std::unique_ptr<rig::RigClient>> clients;
  for (int i = 0; i < sensor_count; ++i) {
    const SensorSetup& setup = scenario.sensors[static_cast<std::size_t>(i)];
    const std::string& name = setup.placement.name;
    netsim::Host& host = network.AddHost(name, setup.host_clock);

    sim::SensorTimingConfig timing = setup.device;
    if (setup.frame_phase_from_seed) {
      core::Rng phase_rng = core::Rng::Derive(scenario.seed, "frame_phase/" + name);
      timing.frame_phase_ms = phase_rng.Uniform(0.0, timing.frame_period_ms);
    }
    // The tracker's errors: the subject's (the scenario's seed) and this sensor's own.
    const std::uint64_t sensor_seed = core::Fnv1a64(name, scenario.seed);
    sensors.push_back(std::make_unique<sim::SimulatedSensor>(
        world, renderer, setup.TruePlacement(), timing, scenario.depth_noise, scenario.tracker,
        simulator.true_clock(), host.clock(), sensor_seed,
        sim::TrackerErrorModel(scenario.tracker_errors, scenario.seed, sensor_seed)));
    sensors.back()->SetInterference(InterferenceOn(scenario, i));
    sensors.back()->SetOutages(SensorOutages(scenario, name));
    if (frame_pool) sensors.back()->SetFramePool(&*frame_pool);
    if (frame_writer || control.on_frame) {
      // Whole frames for the writer (every frame) and for on_frame (those it picks).
      auto picked = [&control](std::uint64_t sequence) {
        return control.on_frame && (!control.frames_observed || control.frames_observed(sequence));
      };
      const bool all = frame_writer.has_value();
      sensors.back()->SetFrameObserver(
          [writer = frame_writer ? &*frame_writer : nullptr, name, i, &control,
           picked](const core::SensorFrame& frame) {
            if (writer != nullptr) writer->Write(name, frame);
            if (picked(frame.sequence)) control.on_frame(i, frame);
          },
          [all, picked](std::uint64_t sequence) { return all || picked(sequence); });
    }

    clients.push_back(std::make_unique<rig::RigClient>(
        scenario.ClientConfig(i, {kServerHostName, scenario.server_address.port}), host.loop(),
        host.OpenTransport(kClientPort), *sensors.back()));
  }

  // The faults: on the network now, the rest at their times. A crashed client's process is
  // gone (its state, its socket); a new one starts at the restart.
  std::vector<rig::RigClient::Stats> earlier_lives(static_cast<std::size_t>(sensor_count));
  const FaultActions fault_actions{
      [&](int i) {
        auto& client = clients[static_cast<std::size_t>(i)];
        if (!client) return;
        client->Stop();
        earlier_lives[static_cast<std::size_t>(i)] =
            Combined(earlier_lives[static_cast<std::size_t>(i)], client->stats());
        client.reset();
        network.FindHost(output.sensor_names[static_cast<std::size_t>(i)])
            ->CloseTransport(kClientPort);
      },
      [&](int i) {
        auto& client = clients[static_cast<std::size_t>(i)];
        if (client) return;
        netsim::Host& host = *network.FindHost(output.sensor_names[static_cast<std::size_t>(i)]);
        client = std::make_unique<rig::RigClient>(
            scenario.ClientConfig(i, {kServerHostName, scenario.server_address.port}), host.loop(),
            host.OpenTransport(kClientPort), *sensors[static_cast<std::size_t>(i)]);
        client->Start();
      }};
  AttackContext attack;
  attack.server = {kServerHostName, scenario.server_address.port};
  attack.schedule = &server_schedule;
  attack.server_clock = &server_host.clock();
  const std::vector<int> network_fault_index =
      InjectFaults(scenario, network, fault_actions, attack);

  // Start everything at true time 0, then sample the clients' sync error once per cycle.
  server.Start();
  // The server writing its output after a cycle's fusion (server.output_write_ms, as the
  // paper's server did): in pct percent of cycles its loop is busy for a time uniform in
  // [min, max] from just after the fusion time on (its own clock), so a measurement arriving
  // meanwhile waits (and, with receive_stamp_in_loop, is stamped late). On the loop's own
  // timers: deterministic.
  core::Rng write_rng = core::Rng::Derive(scenario.seed, "server_output_write");
  std::function<void(std::int64_t)> write_after_fusion;
  if (scenario.server_output_write_ms_max > 0.0) {
    write_after_fusion = [&](std::int64_t cycle) {
      if (write_rng.Bernoulli(scenario.server_output_write_pct * 0.01)) {
        server_host.host_loop().BusyFor(
            std::llround(write_rng.Uniform(scenario.server_output_write_ms_min,
                                           scenario.server_output_write_ms_max) *
                         1e6));
      }
      server_host.loop().CallAt(server.schedule().FusionTime(cycle + 1) + 1,
                                [&, cycle] { write_after_fusion(cycle + 1); });
    };
    const std::int64_t first = server.schedule().CycleAt(server_host.clock().NowNs()) + 1;
    server_host.loop().CallAt(server.schedule().FusionTime(first) + 1,
                              [&, first] { write_after_fusion(first); });
  }
  for (auto& client : clients) client->Start();
  const rig::Schedule schedule(scenario.schedule, sensor_count);
  std::function<void()> sample_sync = [&]() {
    for (int i = 0; i < sensor_count; ++i) {
      if (!clients[static_cast<std::size_t>(i)]) continue;  // crashed
      const rig::RigClient& client = *clients[static_cast<std::size_t>(i)];
      if (!client.synchronized()) continue;
      recorder.AddSyncSample(i, core::NsToSeconds(simulator.now_ns()),
                             core::NsToMs(client.SyncedNowNs() - server_host.clock().NowNs()));
    }
    simulator.ScheduleAt(simulator.now_ns() + schedule.cycle_ns(), sample_sync);
  };
  simulator.ScheduleAt(schedule.cycle_ns() / 2, sample_sync);

  // Run a simulated second at a time (the same events in the same order as in one go), so a
  // stop request ends the run with what it has.
  const core::TimeNs end_ns = core::SecondsToNs(scenario.duration_s);
  while (simulator.now_ns() < end_ns) {
    if (control.stop_requested != nullptr && control.stop_requested->load()) {
      output.interrupted = true;
      break;
    }
    simulator.RunUntil(std::min(end_ns, simulator.now_ns() + core::kNsPerS));
    if (control.on_progress) {
      control.on_progress(core::NsToSeconds(simulator.now_ns()), scenario.duration_s);
    }
  }
  for (std::size_t i = 0; i < clients.size(); ++i) {
    rig::RigClient::Stats stats = earlier_lives[i];
    if (clients[i]) {
      clients[i]->Stop();
      stats = Combined(stats, clients[i]->stats());
    }
    output.client_stats.push_back(stats);
  }
  server.Stop();  // the estimates still with the fusion worker, to the recorder
  if (fault_monitor) {
    const std::int64_t last_fused =
        server_schedule.NextFusionCycle(server_host.clock().NowNs()) - 1;
    output.faults =
        fault_monitor->Finish(simulator.now_ns(), last_fused, network, network_fault_index);
    // An attack's record: what the attacker sent.
    for (std::size_t i = 0; i < output.faults.size() && i < attack.sent.size(); ++i) {
      if (!scenario.faults[i].IsAttack()) continue;
      output.faults[i].has_network = true;
      output.faults[i].network.seen = attack.sent[i];
    }
  }

  // Close the files and collect what the rig produced.
  recorder.Finish();
  output.metrics = recorder.metrics();
  output.has_truth = true;
  CollectServerOutput(server, output);
  for (const auto& sensor : sensors) output.frames_rendered += sensor->frames_rendered();
  if (frame_writer) {
    output.saved_frames = true;
    output.frames_saved = frame_writer->saved();
    output.frames_not_saved = frame_writer->failed();
    output.frame_error = frame_writer->first_error();
  }
  output.has_network = true;
  output.network_stats = network.stats();
  output.network_in_flight = network.in_flight();
  output.events_run = simulator.events_run();
  output.trace_hash = simulator.trace_hash();
  output.simulated_s = core::NsToSeconds(simulator.now_ns());
  output.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return output;
}

}  // namespace trigait::harness
