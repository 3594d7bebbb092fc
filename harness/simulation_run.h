#pragma once
// The composition root of a simulated run: the unchanged production rig (clients, server)
// wired to the simulated world (sim/) and the simulated network and clocks (netsim/).
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/joint.h"
#include "core/vec3.h"
#include "harness/fault_run.h"
#include "harness/geometry_preview.h"
#include "harness/run_recorder.h"
#include "harness/scenario.h"
#include "netsim/network.h"
#include "rig/client.h"
#include "rig/server.h"
#include "sim/depth_renderer.h"
#include "sim/world.h"

namespace trigait::harness {

/// What the command line may override in a scenario.
struct RunOptions {
  std::optional<std::uint64_t> seed;
  std::optional<double> duration_s;
  bool save_frames = false;   ///< --save-frames: every rendered frame as images (frame_writer.h)
  bool figures_only = false;  ///< --figures-only: results.json alone (RunControl::write_rows)
  int threads = 1;            ///< --threads (RunControl::threads)
};

/// Applies the overrides of `options` to `scenario`.
Scenario WithOptions(Scenario scenario, const RunOptions& options);

/// Everything a run produced, before it is turned into files.
struct RunOutput {
  std::string scenario_name;
  std::uint64_t seed = 0;
  double simulated_s = 0.0;
  double wall_s = 0.0;
  /// The run was stopped (RunControl::stop_requested) before the scenario's end:
  /// simulated_s is what it covers.
  bool interrupted = false;
  std::vector<std::string> sensor_names;
  /// The rig's sensor poses (what the rig is told: calibrated) and the scene, for the report's
  /// plan of the rig (results.json `rig`).
  std::vector<core::SensorPlacement> sensor_placements;
  sim::SceneConfig scene;
  /// The points the world has (in "fused" even when never fused); in live runs the scene's.
  std::vector<core::JointId> tracked_joints;
  /// The designed interval between two datagrams of one client (the schedule's cycle), ms.
  double designed_interval_ms = 0.0;
  /// The walk's motion as the world made it (results.json `motion`; simulated walks only):
  /// the gait cycle cut from the clip, and what a TRC marker recording's conversion found.
  struct Motion {
    bool present = false;
    std::string clip;
    sim::GaitCycle cycle;
    double path_step_length_m = 0.0;
    bool marker_recording = false;
    sim::MarkerClipReport markers;
  };
  Motion motion;

  /// What the run's rows (estimates, receptions, sync samples) add up to; the rows themselves
  /// were streamed to their files (RunControl::out_dir) as they came.
  RunMetrics metrics;
  /// Every estimate was compared with the ground truth (simulated runs; not real ones).
  bool has_truth = false;

  rig::RigServer::Stats server_stats;
  /// Each client's counters, in sensor order (empty in live server runs).
  /// Per sensor, its client's counts (summed over a client that crashed and restarted).
  std::vector<rig::RigClient::Stats> client_stats;
  /// The scenario's faults: what each did and how the rig came back (results.json `faults`).
  std::vector<FaultRecord> faults;
  /// What the simulated network did with the datagrams (simulated runs only): every datagram
  /// sent is delivered, lost (loss_pct), dropped by a full link queue, undeliverable, or still
  /// in flight when the run ended.
  bool has_network = false;
  netsim::Network::Stats network_stats;
  std::uint64_t network_in_flight = 0;
  /// Why estimates were not made: (method, joint, reason) -> count.
  std::map<rig::RigServer::FailureKey, std::uint64_t> failure_counts;
  /// What the sensors reported: (sensor index, joint, tracking state) -> count.
  std::map<rig::RigServer::StateKey, std::uint64_t> state_counts;
  std::uint64_t rejected_datagrams = 0;
  std::uint64_t frames_rendered = 0;
  std::uint64_t events_run = 0;
  /// A hash over the simulator's event trace: equal for equal seeds.
  std::uint64_t trace_hash = 0;
  /// What the rig can see of the scene, from ground truth (simulated runs only).
  GeometryPreview geometry_preview;
  /// The simulated tracker's common offset per tracked joint, in the body frame (forward,
  /// left, up), metres: the part of its error that is the same for every sensor, so that no
  /// fusion can remove it (empty when sensor_model.tracker_errors is off).
  std::map<core::JointId, core::Vec3> tracker_common_offset_m;
  /// RunControl::save_frames: the frames written and those that could not be (first reason).
  bool saved_frames = false;
  std::uint64_t frames_saved = 0;
  std::uint64_t frames_not_saved = 0;
  std::string frame_error;
};

/// A RunOutput with the scenario's identity: name, seed, sensor names, designed interval, and
/// the simulated tracker's common offsets.
RunOutput StartOutput(const Scenario& scenario);

/// Copies the server's counters (stats, failures, tracking states, rejections) into `output`.
void CollectServerOutput(const rig::RigServer& server, RunOutput& output);

/// Builds the scenario's simulated world (the mannequin and its motion, or the board). What
/// stops it (a missing clip, a line too short for the script) is a ScenarioError with key
/// "scene".
std::unique_ptr<sim::World> BuildWorld(const Scenario& scenario);

/// The interference on sensor `sensor_index` of the scenario (DepthNoiseConfig::interference):
/// a beat from each other sensor whose view overlaps its own (sim::ViewsOverlap), its phase
/// drawn from the seed per pair of sensors. None when interference is off.
sim::Interference InterferenceOn(const Scenario& scenario, int sensor_index);

/// How a caller follows and stops a run.
struct RunControl {
  /// When it becomes true the run ends at the next simulated second, with what it has so far
  /// (RunOutput::interrupted). Read from the run's thread; may be set by a signal handler.
  const std::atomic<bool>* stop_requested = nullptr;
  /// Called after each simulated second with the simulated and the total time, s.
  std::function<void(double simulated_s, double total_s)> on_progress;
  /// The folder (it must exist) the run streams trajectories.csv, timing.csv and sync.csv to
  /// as it goes (run_recorder.h); empty: no files, only the figures.
  std::string out_dir;
  /// Every rendered frame as images under out_dir/frames (harness/frame_writer.h).
  bool save_frames = false;
  /// The rows go to out_dir's CSV files; false: the figures alone (results.json's `files`
  /// then say `written: false`), for long render-free runs and sweeps, whose hour of rows
  /// (3.5 million trajectory rows, 1.8 GB) no disk takes at 10,000x real time.
  bool write_rows = true;
  /// The fused method whose estimates trajectories.trc holds (beside the ground truth).
  std::string trc_method = "filtered";
  /// Threads for the run (1-64): with more than one, the sensors' frames are made ahead on
  /// threads - 1 workers, each with its own copy of the world (sim/frame_pool.h). The results
  /// are the same for every count; only wall_s changes.
  int threads = 1;
  /// Called with every measurement the server accepted (optional; `trigait calibrate`).
  std::function<void(const rig::MeasurementMessage&)> on_measurement;
  /// Called with every frame a simulated sensor rendered (whole, whatever its client reads),
  /// by sensor index (optional); with `frames_observed`, only the frames it picks by sequence
  /// (the others carry only the pixels their client reads, so cost far less).
  std::function<void(int sensor, const core::SensorFrame&)> on_frame;
  std::function<bool(std::uint64_t sequence)> frames_observed;
};

/// Runs `scenario` in simulation, faster than real time. Throws std::runtime_error (with a
/// message naming the problem) when the world cannot be built, e.g. a missing motion clip.
RunOutput RunSimulation(const Scenario& scenario, const RunControl& control = {});

/// The same run in a world already built from the scenario's scene (BuildWorld), rendered by
/// `renderer` (made for that world, of the sensors' image size: std::invalid_argument
/// otherwise), so that many runs of one scene (a sweep, a test) build it once. The run poses
/// the world at its own times (World::SetTime is absolute): the results do not depend on what
/// the world or the renderer did before.
RunOutput RunSimulationIn(const Scenario& scenario, sim::World& world, sim::DepthRenderer& renderer,
                          const RunControl& control = {});

}  // namespace trigait::harness
