#include "harness/results.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>
#include <tuple>

#include "rig/rig_server.h"
#include "sim/world.h"

namespace trigait::harness {
namespace {

using nlohmann::json;

double Round(double value, int decimals) { return RoundForOutput(value, decimals); }

json VectorMm(const Eigen::Vector3d& v_m) {
  return json::array(
      {Round(v_m.x() * 1000.0, 3), Round(v_m.y() * 1000.0, 3), Round(v_m.z() * 1000.0, 3)});
}

json TimingJson(const TimingFigures& figures) {
  return {{"frames", figures.frames},
          {"within_1ms_pct", Round(figures.within_1ms_pct(), 3)},
          {"max_error_ms", Round(figures.max_error_ms, 4)},
          {"mean_abs_error_ms", Round(figures.mean_abs_error_ms(), 4)}};
}

json AccuracyJson(const RunMetrics& metrics) {
  json accuracy = json::object();
  for (const auto& [method, figures] : metrics.accuracy) {
    json entry;
    entry["rmse_mm"] = Round(figures.all.rmse() * 1000.0, 4);
    entry["n"] = figures.all.count();
    json joints = json::object();
    for (const auto& [joint, stats] : figures.per_joint) {
      joints[std::string(core::JointName(joint))] = {{"rmse_mm", Round(stats.rmse() * 1000.0, 4)},
                                                     {"n", stats.count()},
                                                     {"bias_mm", VectorMm(stats.bias())},
                                                     {"std_mm", VectorMm(stats.stddev())}};
    }
    entry["per_joint"] = joints;
    accuracy[method] = entry;
  }
  return accuracy;
}

// One gait parameter: the fused tracks', the ground truth's and the error (fused - truth, and
// in % of the truth); a value a side cannot give is left out (or 0 with `all_keys`: the schema).
json GaitParameterJson(const std::optional<double>& fused, const std::optional<double>& truth,
                       int decimals, bool all_keys) {
  json entry = json::object();
  const auto put = [&](const char* key, const std::optional<double>& value, int places) {
    if (value && std::isfinite(*value)) {
      entry[key] = Round(*value, places);
    } else if (all_keys) {
      entry[key] = 0.0;
    }
  };
  put("fused", fused, decimals);
  put("truth", truth, decimals);
  const bool both = fused && truth && std::isfinite(*fused) && std::isfinite(*truth);
  put("error", both ? std::optional<double>(*fused - *truth) : std::nullopt, decimals);
  put("error_pct",
      both && *truth != 0.0 ? std::optional<double>(100.0 * (*fused - *truth) / std::abs(*truth))
                            : std::nullopt,
      3);
  return entry;
}

json GaitEventsJson(const gait::GaitSummary& summary) {
  return {{"passes", summary.passes},
          {"turns_excluded", summary.turns_excluded},
          {"excluded_s", Round(summary.excluded_s, 3)},
          {"heel_strikes", summary.heel_strikes},
          {"toe_offs", summary.toe_offs},
          {"steps", summary.steps},
          {"strides", summary.strides}};
}

// Gait parameters (gait/gait_analysis.h) from the most accurate fused method's tracks that has
// steps, against the same analysis of the ground truth at the same times. With `all_keys`
// every key, 0 where there is no value (the schema checks are validated against).
json GaitJson(const RunMetrics& metrics, bool all_keys) {
  std::optional<std::size_t> best;
  double best_rmse = 0.0;
  for (std::size_t i = 0; i < kGaitMethods.size(); ++i) {
    const auto accuracy = metrics.accuracy.find(kGaitMethods[i]);
    if (metrics.gait[i].fused.summary().steps == 0) continue;
    const double rmse = accuracy != metrics.accuracy.end() ? accuracy->second.all.rmse() : 1e300;
    if (!best || rmse < best_rmse) {
      best = i;
      best_rmse = rmse;
    }
  }
  gait::GaitSummary fused;
  gait::GaitSummary truth;
  if (best) {
    fused = metrics.gait[*best].fused.summary();
    if (metrics.gait[*best].has_truth) truth = metrics.gait[*best].truth.summary();
  }
  json out;
  if (best) out["method"] = kGaitMethods[*best];
  out["cadence_steps_per_min"] =
      GaitParameterJson(fused.cadence_steps_per_min, truth.cadence_steps_per_min, 3, all_keys);
  out["step_length_m"] = GaitParameterJson(fused.step_length_m, truth.step_length_m, 4, all_keys);
  out["stride_length_m"] =
      GaitParameterJson(fused.stride_length_m, truth.stride_length_m, 4, all_keys);
  out["step_width_m"] = GaitParameterJson(fused.step_width_m, truth.step_width_m, 4, all_keys);
  out["speed_m_s"] = GaitParameterJson(fused.speed_m_s, truth.speed_m_s, 4, all_keys);
  out["stance_pct"] = GaitParameterJson(fused.stance_pct, truth.stance_pct, 3, all_keys);
  out["swing_pct"] = GaitParameterJson(fused.swing_pct, truth.swing_pct, 3, all_keys);
  json per_side = json::object();
  for (const gait::Side side : {gait::Side::kLeft, gait::Side::kRight}) {
    const gait::SideSummary& f = fused.per_side[static_cast<std::size_t>(side)];
    const gait::SideSummary& t = truth.per_side[static_cast<std::size_t>(side)];
    per_side[gait::SideName(side)] = {
        {"step_length_m", GaitParameterJson(f.step_length_m, t.step_length_m, 4, all_keys)},
        {"step_time_s", GaitParameterJson(f.step_time_s, t.step_time_s, 4, all_keys)},
        {"stride_length_m", GaitParameterJson(f.stride_length_m, t.stride_length_m, 4, all_keys)},
        {"stance_pct", GaitParameterJson(f.stance_pct, t.stance_pct, 3, all_keys)},
        {"swing_pct", GaitParameterJson(f.swing_pct, t.swing_pct, 3, all_keys)},
        {"steps", f.steps},
        {"strides", f.strides}};
  }
  out["per_side"] = per_side;
  out["events"] = {{"fused", GaitEventsJson(fused)}, {"truth", GaitEventsJson(truth)}};
  return out;
}

// The rig as the run saw it: each sensor's pose (the rig's, calibrated) and horizontal field
// of view, and the scene's walking line or board (for the report's plan of the rig).
json RigJson(const RunOutput& output) {
  const auto xyz = [](const core::Vec3& p) {
    return json::array({Round(p.x, 4), Round(p.y, 4), Round(p.z, 4)});
  };
  json sensors = json::object();
  for (const core::SensorPlacement& placement : output.sensor_placements) {
    const core::CameraIntrinsics& k = placement.intrinsics;
    // Pinhole: 2 atan(w / 2 f) (the lens widens the edge a little).
    const double fov_deg = 2.0 * std::atan(0.5 * k.width_px / k.fx_px) * 180.0 / std::numbers::pi;
    sensors[placement.name] = {{"position_m", xyz(placement.p_WC_m)},
                               {"yaw_deg", Round(placement.yaw_deg, 4)},
                               {"pitch_deg", Round(placement.pitch_deg, 4)},
                               {"roll_deg", Round(placement.roll_deg, 4)},
                               {"horizontal_fov_deg", Round(fov_deg, 3)}};
  }
  json rig = {{"sensors", sensors}};
  if (output.scene.kind == sim::SceneConfig::Kind::kWalk) {
    rig["walking_line_m"] =
        json::array({xyz(output.scene.walk.line_start_m), xyz(output.scene.walk.line_end_m)});
  } else {
    rig["board_m"] = xyz(output.scene.board.p_W_center_m);
  }
  return rig;
}

// The walk's motion: the gait cycle cut from the clip, and a marker recording's conversion.
json MotionJson(const RunOutput::Motion& motion) {
  const sim::GaitCycle& c = motion.cycle;
  json out = {{"clip", motion.clip},
              {"cycle_s", Round(c.duration_s, 6)},
              {"cycle_match_deg", Round(c.match_error_deg, 3)},
              {"clip_speed_m_s", Round(c.speed_m_per_s, 4)},
              {"clip_step_length_m", Round(c.step_length_m, 4)},
              {"path_step_length_m", Round(motion.path_step_length_m, 4)}};
  if (motion.marker_recording) {
    const sim::MarkerClipReport& m = motion.markers;
    auto sides = [](const std::array<double, 2>& values) {
      return json{{"left", Round(values[0], 4)}, {"right", Round(values[1], 4)}};
    };
    out["markers"] = {{"frames", m.frames},
                      {"dropped_end_frames", m.dropped_end_frames},
                      {"filled_samples", m.filled_samples},
                      {"belt_speed_m_s", Round(m.belt_speed_m_per_s, 4)},
                      {"up_axis", m.up_axis},
                      {"pelvis_width_m", Round(m.pelvis_width_m, 4)},
                      {"pelvis_depth_m", Round(m.pelvis_depth_m, 4)},
                      {"thigh_length_m", sides(m.thigh_length_m)},
                      {"shank_length_m", sides(m.shank_length_m)},
                      {"knee_ankle_source",
                       {{"left", m.knee_ankle_source[0]}, {"right", m.knee_ankle_source[1]}}},
                      {"trunk_from_markers", m.has_trunk}};
  }
  return out;
}

// The timing metric and the sync error (overall and per sensor).
json TimingSectionJson(const RunOutput& output) {
  const RunMetrics& metrics = output.metrics;
  json timing = TimingJson(metrics.timing);
  timing["designed_interval_ms"] = Round(output.designed_interval_ms, 6);
  json per_sensor = json::object();
  json sync_per_sensor = json::object();
  for (std::size_t i = 0; i < output.sensor_names.size(); ++i) {
    const std::string& name = output.sensor_names[i];
    per_sensor[name] = TimingJson(
        i < metrics.timing_per_sensor.size() ? metrics.timing_per_sensor[i] : TimingFigures{});
    const fusion::QuantileSketch sketch = i < metrics.sync_per_sensor.size()
                                              ? metrics.sync_per_sensor[i].abs_error_ms
                                              : fusion::QuantileSketch(1e-3, 1e-6);
    sync_per_sensor[name] = {{"p50", Round(sketch.Percentile(50.0), 6)},
                             {"max", Round(sketch.max(), 6)},
                             {"samples", sketch.count()}};
  }
  timing["per_sensor"] = per_sensor;
  const fusion::QuantileSketch& sync = metrics.sync.abs_error_ms;
  timing["sync_error_ms"] = {{"p50", Round(sync.Percentile(50.0), 6)},
                             {"p99", Round(sync.Percentile(99.0), 6)},
                             {"max", Round(sync.max(), 6)},
                             {"samples", sync.count()},
                             {"per_sensor", sync_per_sensor}};
  return timing;
}

// Per file: the rows made and those that could not be written (with the first reason).
json FilesJson(const RunMetrics& metrics) {
  json files = json::object();
  for (const RunFile file : kAllRunFiles) {
    const std::string key = RunFileKey(file);
    const auto made = metrics.rows.find(file);
    const auto lost = metrics.lost_rows.find(file);
    json entry = {{"rows", made == metrics.rows.end() ? 0 : made->second},
                  {"lost", lost == metrics.lost_rows.end() ? 0 : lost->second},
                  {"written", metrics.rows_written}};
    if (const auto error = metrics.write_errors.find(file); error != metrics.write_errors.end()) {
      entry["error"] = error->second;
    }
    files[key] = entry;
  }
  return files;
}

}  // namespace

double RoundForOutput(double value, int decimals) {
  if (!std::isfinite(value)) return 0.0;
  const double scale = std::pow(10.0, decimals);
  return std::round(value * scale) / scale;
}

json BuildResults(const RunOutput& output) {
  json results;
  results["scenario"] = output.scenario_name;
  results["seed"] = output.seed;
  results["simulated_s"] = Round(output.simulated_s, 6);
  results["wall_s"] = Round(output.wall_s, 3);
  results["realtime_factor"] =
      output.wall_s > 0.0 ? Round(output.simulated_s / output.wall_s, 3) : 0.0;
  results["interrupted"] = output.interrupted;

  // Fused positions per joint (trilateration), in the fixed joint order. Every joint of the
  // world, and every joint some sensor reported, is listed, with 0 when the trilateration never
  // had an answer for it (so "fused.min" sees it).
  std::map<core::JointId, std::int64_t> fused_counts = output.metrics.fused;
  for (const core::JointId joint : output.tracked_joints) fused_counts[joint] += 0;
  for (const auto& [key, count] : output.failure_counts) fused_counts[std::get<1>(key)] += 0;
  json fused = json::object();
  for (const auto& [joint, count] : fused_counts)
    fused[std::string(core::JointName(joint))] = count;
  results["fused"] = fused;

  // Accuracy against ground truth, per method and joint.
  if (output.has_truth) results["accuracy"] = AccuracyJson(output.metrics);

  // The rig and the scene, when the run has them (simulated runs; live runs name the sensors).
  if (!output.sensor_placements.empty()) results["rig"] = RigJson(output);
  if (output.motion.present) results["motion"] = MotionJson(output.motion);

  // Gait parameters, when the scene's points include the hips and ankles (a walk).
  const auto tracks = [&](core::JointId joint) {
    return std::find(output.tracked_joints.begin(), output.tracked_joints.end(), joint) !=
           output.tracked_joints.end();
  };
  if (tracks(core::JointId::kHipLeft) && tracks(core::JointId::kHipRight) &&
      tracks(core::JointId::kAnkleLeft) && tracks(core::JointId::kAnkleRight)) {
    results["gait"] = GaitJson(output.metrics, false);
  }

  // What the rig could see of the scene, from ground truth (simulated runs).
  if (!output.geometry_preview.points.empty()) {
    results["geometry_preview"] = GeometryPreviewJson(output.geometry_preview);
  }

  // The simulated tracker's error that every sensor shares (no fusion can remove it).
  if (!output.tracker_common_offset_m.empty()) {
    json offsets = json::object();
    for (const auto& [joint, offset_m] : output.tracker_common_offset_m) {
      offsets[std::string(core::JointName(joint))] = {
          Round(offset_m.x * 1e3, 2), Round(offset_m.y * 1e3, 2), Round(offset_m.z * 1e3, 2),
          Round(offset_m.Norm() * 1e3, 2)};
    }
    results["sensor_model"]["tracker_common_offset_mm"] = offsets;
  }

  // Timing: the paper's per-frame time error, and the sync error.
  results["timing"] = TimingSectionJson(output);

  // What the server refused, and run bookkeeping.
  results["rejected_datagrams"] = output.rejected_datagrams;
  const rig::RigServer::Stats& s = output.server_stats;
  results["server"] = {{"received", s.received},
                       {"rejected_malformed", s.rejected_malformed},
                       {"rejected_unknown_sensor", s.rejected_unknown_sensor},
                       {"rejected_duplicate", s.rejected_duplicate},
                       {"rejected_stale", s.rejected_stale},
                       {"rejected_future", s.rejected_future},
                       {"rejected_implausible_time", s.rejected_implausible_time},
                       {"rejected_unauthenticated", s.rejected_unauthenticated},
                       {"rejected_replayed", s.rejected_replayed},
                       {"sync_rate_limited", s.sync_rate_limited},
                       {"measurements_missing", s.measurements_missing},
                       {"measurements_accepted", s.measurements_accepted},
                       {"fusion_failures", s.fusion_failures},
                       {"sync_answered", s.sync_answered},
                       {"estimates", s.estimates},
                       {"swaps_repaired", s.swaps_repaired}};
  // What the simulated network did with every datagram (nothing it drops is silent).
  if (output.has_network) {
    const netsim::Network::Stats& n = output.network_stats;
    results["network"] = {{"sent", n.sent},
                          {"delivered", n.delivered},
                          {"lost", n.lost},
                          {"overflow", n.overflow},
                          {"undeliverable", n.undeliverable},
                          {"rejected", n.rejected},
                          {"burst_lost", n.burst_lost},
                          {"partitioned", n.partitioned},
                          {"duplicated", n.duplicated},
                          {"fault_delayed", n.fault_delayed},
                          {"in_flight", output.network_in_flight}};
  }
  // The faults injected, and how the rig came back from each.
  if (!output.faults.empty()) {
    json faults = json::array();
    for (const FaultRecord& f : output.faults) {
      json entry = {{"kind", f.kind},
                    {"host", f.host},
                    {"start_s", f.start_s},
                    {"end_s", f.end_s},
                    {"reached", f.reached},
                    {"recovered_after_cycles", f.recovered_after_cycles},
                    {"cycles_incomplete", f.cycles_incomplete},
                    {"measurements_missing", f.measurements_missing}};
      if (!f.host.empty() && f.host != "server") {
        entry["accepted_during"] = f.accepted_during;
        entry["max_send_clock_error_ms"] = Round(f.max_send_clock_error_ms, 3);
      }
      if (f.has_network) {
        entry["datagrams"] = {{"seen", f.network.seen},
                              {"dropped", f.network.dropped},
                              {"duplicated", f.network.duplicated},
                              {"delayed", f.network.delayed},
                              {"tampered", f.network.tampered}};
      }
      faults.push_back(entry);
    }
    results["faults"] = faults;
  }
  // What each sensor's tracker said of each joint.
  json tracking = json::object();
  for (const auto& [key, count] : output.state_counts) {
    const auto& [sensor, joint, state] = key;
    if (sensor < 0 || static_cast<std::size_t>(sensor) >= output.sensor_names.size()) continue;
    const char* state_name = state == core::TrackingState::kTracked    ? "tracked"
                             : state == core::TrackingState::kInferred ? "inferred"
                                                                       : "not_tracked";
    tracking[output.sensor_names[static_cast<std::size_t>(sensor)]]
            [std::string(core::JointName(joint))][state_name] = count;
  }
  results["tracking"] = tracking;

  // Each client's counters.
  json clients = json::object();
  for (std::size_t i = 0; i < output.client_stats.size() && i < output.sensor_names.size(); ++i) {
    const rig::RigClient::Stats& c = output.client_stats[i];
    clients[output.sensor_names[i]] = {{"sent", c.sent},
                                       {"frames_missing", c.frames_missing},
                                       {"late_skipped", c.late_skipped},
                                       {"frames_repeated", c.frames_repeated},
                                       {"send_failures", c.send_failures},
                                       {"sync_requests", c.sync_requests},
                                       {"sync_responses", c.sync_responses},
                                       {"sync_samples_rejected", c.sync_samples_rejected},
                                       {"sync_unsynchronized", c.sync_unsynchronized},
                                       {"sync_kisses", c.sync_kisses},
                                       {"clock_steps", c.clock_steps},
                                       {"rejected_unauthenticated", c.rejected_unauthenticated},
                                       {"rejected_replayed", c.rejected_replayed},
                                       {"sends_withheld", c.sends_withheld},
                                       {"time_to_sync_ms", Round(c.time_to_sync_ms, 3)},
                                       {"rejected", c.rejected}};
  }
  results["clients"] = clients;

  // Why estimates were not made, per method, joint and reason.
  json failures = json::object();
  for (const auto& [key, count] : output.failure_counts) {
    const auto& [method, joint, reason] = key;
    failures[method][std::string(core::JointName(joint))][reason] = count;
  }
  results["fusion_failures"] = failures;

  // The rows of the files, and any that could not be written (which fails the run).
  results["files"] = FilesJson(output.metrics);
  // --save-frames: the frames written (and any that could not be, which fails the run).
  if (output.saved_frames) {
    json frames = {{"saved", output.frames_saved}, {"lost", output.frames_not_saved}};
    if (!output.frame_error.empty()) frames["error"] = output.frame_error;
    results["files"]["frames"] = frames;
  }
  results["lost_rows"] = output.metrics.lost_row_total();
  results["frames_rendered"] = output.frames_rendered;
  results["events_run"] = output.events_run;
  char hash_text[32];
  std::snprintf(hash_text, sizeof hash_text, "%016llx",
                static_cast<unsigned long long>(output.trace_hash));
  results["trace_hash"] = hash_text;
  return results;
}

json ResultsSchema(const Scenario& scenario) {
  // One of everything a run can produce: every method's estimate of every point (with its
  // truth), two receptions and a sync sample per sensor, every failure reason, every state,
  // and a geometry preview.
  RunOutput output = StartOutput(scenario);
  output.tracked_joints = sim::World::TrackedPointsOf(scenario.scene);
  output.has_truth = true;
  output.has_network = true;
  RunRecorder recorder(output.sensor_names, output.tracked_joints, "");
  for (const std::string& method : MethodNames(scenario)) {
    for (const core::JointId joint : output.tracked_joints) {
      rig::FusedEstimate estimate;
      estimate.method = method;
      estimate.joint = joint;
      const core::Vec3 truth;
      recorder.AddEstimate(estimate, &truth);
      for (const std::string& reason : rig::RigServer::FailureReasons())
        output.failure_counts[{method, joint, reason}] = 1;
    }
  }
  for (std::size_t i = 0; i < output.sensor_names.size(); ++i) {
    for (int k = 0; k < 2; ++k) {
      rig::ReceptionRecord record;
      record.sensor = output.sensor_names[i];
      record.has_interval = true;
      recorder.AddReception(record);
    }
    recorder.AddSyncSample(static_cast<int>(i), 0.0, 0.0);
    output.client_stats.emplace_back();
    for (const core::JointId joint : output.tracked_joints) {
      for (const core::TrackingState state :
           {core::TrackingState::kTracked, core::TrackingState::kInferred,
            core::TrackingState::kNotTracked}) {
        output.state_counts[{static_cast<int>(i), joint, state}] = 1;
      }
    }
  }
  // One record per fault, with what its kind reports.
  for (const FaultSpec& fault : scenario.faults) {
    FaultRecord record;
    record.kind = FaultKindName(fault.kind);
    record.host = fault.host;
    record.has_network = fault.IsNetworkFault() || fault.IsAttack();
    output.faults.push_back(record);
  }
  output.metrics = recorder.metrics();
  output.geometry_preview.sensor_names = output.sensor_names;
  for (const core::JointId joint : output.tracked_joints) {
    PointPreview point;
    point.joint = joint;
    point.in_view_pct.assign(output.sensor_names.size(), 0.0);
    output.geometry_preview.points.push_back(point);
  }
  // A walk's motion (and a marker recording's conversion) without loading the clip.
  if (scenario.scene.kind == sim::SceneConfig::Kind::kWalk) {
    output.motion.present = true;
    output.motion.clip = scenario.scene.walk.clip_path;
    output.motion.marker_recording = scenario.scene.walk.is_marker_recording();
  }
  json results = BuildResults(output);
  // Gait from two samples has no steps, so none of its parameters: every key a run may have.
  if (results.contains("gait")) results["gait"] = GaitJson(output.metrics, true);
  return results;
}

std::vector<std::string> MethodNames(const Scenario& scenario) {
  std::vector<std::string> names = {"trilateration", "least_squares", "multiview", "filtered"};
  for (const SensorSetup& sensor : scenario.sensors) {
    names.push_back("single_" + sensor.placement.name);
    names.push_back("tracker_" + sensor.placement.name);
  }
  return names;
}

void WriteFileAtomically(const std::string& path, const std::string& text) {
  const std::string temporary = path + ".partial";
  {
    std::ofstream file(temporary, std::ios::binary | std::ios::trunc);
    if (!file) throw std::runtime_error("cannot write " + temporary);
    file << text;
    file.flush();
    if (!file) throw std::runtime_error("cannot write " + temporary + " (disk full?)");
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    throw std::runtime_error("cannot rename " + temporary + " to " + path);
  }
}

}  // namespace trigait::harness
