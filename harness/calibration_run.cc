#include "harness/calibration_run.h"

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "harness/results.h"
#include "rig/rig_geometry.h"

namespace trigait::harness {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

double Round(double value, int decimals) { return RoundForOutput(value, decimals); }

// An angle difference folded into [-180, 180).
double AngleDifference(double a_deg, double b_deg) {
  return a_deg - b_deg - 360.0 * std::floor((a_deg - b_deg + 180.0) / 360.0);
}

}  // namespace

PoseError ComparePoses(const core::SensorPlacement& estimate, const core::SensorPlacement& truth) {
  PoseError error;
  error.position_m = estimate.p_WC_m - truth.p_WC_m;
  error.position_mm = error.position_m.Norm() * 1e3;
  // The angle of R_est^T R_true: acos((trace - 1) / 2).
  const Eigen::Matrix3d relative =
      rig::CameraRotationMatrix(estimate).transpose() * rig::CameraRotationMatrix(truth);
  error.angle_deg = std::acos(std::clamp((relative.trace() - 1.0) / 2.0, -1.0, 1.0)) * kDegPerRad;
  error.yaw_deg = AngleDifference(estimate.yaw_deg, truth.yaw_deg);
  error.pitch_deg = AngleDifference(estimate.pitch_deg, truth.pitch_deg);
  error.roll_deg = AngleDifference(estimate.roll_deg, truth.roll_deg);
  return error;
}

CalibrationOutput RunCalibration(const Scenario& scenario, const std::string& reference,
                                 const RunControl& control, int max_floor_frames) {
  const auto wall_start = std::chrono::steady_clock::now();
  CalibrationOutput output;
  output.scenario_name = scenario.name;
  output.seed = scenario.seed;
  const int sensor_count = static_cast<int>(scenario.sensors.size());
  rig::CalibrationConfig config;
  config.seed = scenario.seed;
  if (!reference.empty()) {
    const auto at =
        std::find_if(scenario.sensors.begin(), scenario.sensors.end(),
                     [&](const SensorSetup& s) { return s.placement.name == reference; });
    if (at == scenario.sensors.end()) {
      throw ScenarioError(scenario.source_path, 0, "--reference",
                          "no sensor is named '" + reference + "'");
    }
    config.reference_sensor = static_cast<int>(at - scenario.sensors.begin());
  }
  output.reference =
      scenario.sensors[static_cast<std::size_t>(config.reference_sensor)].placement.name;
  for (const SensorSetup& sensor : scenario.sensors) {
    output.given.push_back(sensor.placement);
    output.truth.push_back(sensor.TruePlacement());
  }

  // The walk, with the collector listening: a floor from one frame a second per sensor (the
  // first max_floor_frames), every accepted measurement.
  rig::CalibrationCollector collector(sensor_count);
  std::vector<int> floor_frames(static_cast<std::size_t>(sensor_count), 0);
  const rig::RigGeometry nominal = scenario.Geometry();
  RunControl run = control;
  run.out_dir.clear();  // no rows: the calibration is the output
  run.save_frames = false;
  run.on_measurement = [&](const rig::MeasurementMessage& m) { collector.AddMeasurement(m); };
  run.frames_observed = [](std::uint64_t sequence) { return sequence % 30 == 0; };
  run.on_frame = [&](int sensor, const core::SensorFrame& frame) {
    int& taken = floor_frames[static_cast<std::size_t>(sensor)];
    if (taken >= max_floor_frames || frame.sequence % 30 != 0) return;
    ++taken;
    const core::SensorPlacement& given = nominal.sensors[static_cast<std::size_t>(sensor)];
    collector.AddFloor(sensor, rig::FloorFromDepth(frame.depth, given.intrinsics, given, config));
  };
  const RunOutput ran = RunSimulation(scenario, run);
  output.simulated_s = ran.simulated_s;
  output.interrupted = ran.interrupted;

  output.sensors = rig::Calibrate(collector, nominal, config);
  output.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return output;
}

nlohmann::json CalibrationJson(const CalibrationOutput& output) {
  nlohmann::json sensors = nlohmann::json::object();
  nlohmann::json errors = nlohmann::json::object();
  nlohmann::json given_errors = nlohmann::json::object();
  for (std::size_t i = 0; i < output.sensors.size(); ++i) {
    const rig::SensorCalibration& s = output.sensors[i];
    const core::SensorPlacement& p = s.placement;
    sensors[p.name] = {
        {"position_m", {Round(p.p_WC_m.x, 5), Round(p.p_WC_m.y, 5), Round(p.p_WC_m.z, 5)}},
        {"yaw_deg", Round(p.yaw_deg, 4)},
        {"pitch_deg", Round(p.pitch_deg, 4)},
        {"roll_deg", Round(p.roll_deg, 4)},
        {"floor_frames", s.floor_frames},
        {"floor_rms_mm", Round(s.floor_rms_mm, 2)},
        {"pairs", s.pairs},
        {"inliers", s.inliers},
        {"rms_mm", Round(s.rms_mm, 2)}};
    if (i < output.truth.size()) {
      const PoseError e = ComparePoses(p, output.truth[i]);
      errors[p.name] = {{"position_mm", Round(e.position_mm, 2)},
                        {"angle_deg", Round(e.angle_deg, 3)},
                        {"position_error_mm",
                         {Round(e.position_m.x * 1e3, 2), Round(e.position_m.y * 1e3, 2),
                          Round(e.position_m.z * 1e3, 2)}},
                        {"yaw_deg", Round(e.yaw_deg, 3)},
                        {"pitch_deg", Round(e.pitch_deg, 3)},
                        {"roll_deg", Round(e.roll_deg, 3)}};
    }
    if (i < output.truth.size() && i < output.given.size()) {
      const PoseError e = ComparePoses(output.given[i], output.truth[i]);
      given_errors[p.name] = {{"position_mm", Round(e.position_mm, 2)},
                              {"angle_deg", Round(e.angle_deg, 3)}};
    }
  }
  return {{"scenario", output.scenario_name},
          {"seed", output.seed},
          {"reference", output.reference},
          {"simulated_s", Round(output.simulated_s, 3)},
          {"interrupted", output.interrupted},
          {"sensors", sensors},
          {"error", errors},
          {"given_error", given_errors}};
}

std::string CalibrationFragment(const CalibrationOutput& output, const std::string& json_path) {
  std::ostringstream out;
  out << "# The rig's calibration estimated by `trigait calibrate` from " << output.scenario_name
      << " (seed " << output.seed << ", reference " << output.reference << ").\n"
      << "# Put this under the scenario's rig section (or run with\n"
      << "# --set rig.calibration=" << json_path << "): the server is told these poses,\n"
      << "# the simulated sensors stay where they really are.\n"
      << "rig:\n  calibration: " << json_path << "\n";
  return out.str();
}

std::string CalibrationTable(const CalibrationOutput& output) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line,
                "calibration of %s  seed %llu  from %.1f s of walk  (reference %s)\n",
                output.scenario_name.c_str(), static_cast<unsigned long long>(output.seed),
                output.simulated_s, output.reference.c_str());
  out << line;
  out << "  sensor   x (m)    y (m)    z (m)   yaw     pitch   roll    pairs  inliers  rms (mm)"
         "   error: position (mm)  angle (deg)   given: (mm)  (deg)\n";
  for (std::size_t i = 0; i < output.sensors.size(); ++i) {
    const rig::SensorCalibration& s = output.sensors[i];
    const core::SensorPlacement& p = s.placement;
    const PoseError e = ComparePoses(p, output.truth[i]);
    const PoseError g = ComparePoses(output.given[i], output.truth[i]);
    std::snprintf(line, sizeof line,
                  "  %-6s %7.4f  %7.4f  %7.4f  %7.2f %7.2f %7.2f  %6d  %6d  %7.1f   %14.1f  %12.3f"
                  "   %11.1f  %6.2f\n",
                  p.name.c_str(), p.p_WC_m.x, p.p_WC_m.y, p.p_WC_m.z, p.yaw_deg, p.pitch_deg,
                  p.roll_deg, s.pairs, s.inliers, s.rms_mm, e.position_mm, e.angle_deg,
                  g.position_mm, g.angle_deg);
    out << line;
  }
  return out.str();
}

}  // namespace trigait::harness
