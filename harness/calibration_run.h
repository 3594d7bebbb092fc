#pragma once
// `trigait calibrate`: the scenario's rig runs its walk in simulation (the production clients
// and server, told the scenario's calibration); a rig::CalibrationCollector takes the floor
// from each sensor's frames (one a second, up to max_floor_frames) and every measurement the
// server accepts, then rig::Calibrate estimates every sensor's pose. In simulation the true
// poses (calibration plus mounting error) are known, so the estimate's error is reported too.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/camera.h"
#include "harness/scenario.h"
#include "harness/simulation_run.h"
#include "rig/calibration.h"

namespace trigait::harness {

struct CalibrationOutput {
  std::string scenario_name;
  std::uint64_t seed = 0;
  std::string reference;  ///< the sensor whose heading and (x, y) define the world
  double simulated_s = 0.0;
  double wall_s = 0.0;
  bool interrupted = false;
  std::vector<rig::SensorCalibration> sensors;  ///< the estimates, in the scenario's order
  std::vector<core::SensorPlacement> given;     ///< the scenario's calibration
  std::vector<core::SensorPlacement> truth;     ///< the simulated sensors' true poses
};

/// How far an estimated pose is from the true one.
struct PoseError {
  core::Vec3 position_m;     ///< estimate - truth
  double position_mm = 0.0;  ///< its length
  double angle_deg = 0.0;    ///< the rotation between the two camera orientations
  double yaw_deg = 0.0, pitch_deg = 0.0, roll_deg = 0.0;  ///< estimate - truth
};
PoseError ComparePoses(const core::SensorPlacement& estimate, const core::SensorPlacement& truth);

/// Runs the calibration of `scenario` (see the header comment). `reference` names the sensor
/// that keeps its given heading and (x, y) ("" : the first). Throws ScenarioError for an
/// unknown reference name, std::runtime_error (naming the sensor) when a pose cannot be
/// estimated.
CalibrationOutput RunCalibration(const Scenario& scenario, const std::string& reference,
                                 const RunControl& control = {}, int max_floor_frames = 10);

/// DIR/calibration.json: { "scenario", "seed", "reference", "simulated_s",
///   "sensors": { NAME: { "position_m": [x, y, z], "yaw_deg", "pitch_deg", "roll_deg",
///                        "floor_frames", "floor_rms_mm", "pairs", "inliers", "rms_mm" } },
///   "error": { NAME: { "position_mm", "angle_deg", "position_error_mm": [dx, dy, dz],
///                      "yaw_deg", "pitch_deg", "roll_deg" } },      // simulation: vs the truth
///   "given_error": { NAME: { "position_mm", "angle_deg" } } }      // the scenario's own
nlohmann::json CalibrationJson(const CalibrationOutput& output);

/// A scenario fragment that makes a rig run with the calibration in `json_path`.
std::string CalibrationFragment(const CalibrationOutput& output, const std::string& json_path);

/// The estimate and its errors as a table for the terminal.
std::string CalibrationTable(const CalibrationOutput& output);

}  // namespace trigait::harness
