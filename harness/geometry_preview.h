#pragma once
// What a rig can see of its scene, from ground truth alone, before any run: for each tracked
// point, how often each sensor has it in its image and depth range (no occlusion, no noise),
// how far it is from the sensor plane, and the paper's error gain r / z (a range error dr
// becomes a height error of about (r / z) dr). `trigait check` prints it; a what-if study of
// rig geometry reads it in a second instead of a run.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/joint.h"
#include "harness/scenario.h"
#include "sim/world.h"

namespace trigait::harness {

/// One tracked point over the scene.
struct PointPreview {
  core::JointId joint = core::JointId::kHipLeft;
  /// Per sensor (scenario order): the share of the samples in which it has the point in view
  /// (image and depth range), %.
  std::vector<double> in_view_pct;
  /// The share of the samples in which the first three sensors all have it in view: the
  /// trilateration's inputs exist, %.
  double in_view_of_all_three_pct = 0.0;
  /// The share in which at least two sensors (any of them) have it in view: multiview's
  /// inputs exist (its min_views default), %.
  double in_view_of_two_pct = 0.0;
  /// Distance from the sensor plane on the configured side (negative: the wrong side), m.
  double plane_distance_min_m = 0.0;
  double plane_distance_max_m = 0.0;
  /// Mean over the samples of (mean range to k1, k2, k3) / (distance from the plane).
  double mean_error_gain = 0.0;
};

struct GeometryPreview {
  double sample_interval_s = 0.0;
  int samples = 0;
  std::vector<std::string> sensor_names;
  std::vector<PointPreview> points;
};

/// Samples the scene of `scenario` (built as `world`) every `sample_interval_s` over its
/// duration, seen from the sensors' true poses (calibration plus mounting error), and the
/// plane of their calibration. Throws std::invalid_argument for an interval <= 0 or fewer
/// than 3 sensors (a loaded scenario always has at least 3).
GeometryPreview PreviewGeometry(const Scenario& scenario, sim::World& world,
                                double sample_interval_s = 0.1);

/// The preview as a table for the terminal, with its warnings.
std::string GeometryPreviewTable(const GeometryPreview& preview);

/// One "warning: ..." line for each joint that is in view of all three sensors less than half
/// the time, or that crosses to the wrong side of the sensor plane; "" when none.
std::string GeometryPreviewWarnings(const GeometryPreview& preview);

/// The preview as JSON (results.json's "geometry_preview", `trigait check --json`):
/// { "sample_interval_s", "samples", "points": { "<joint>": { "in_view_pct": { "<sensor>": % },
///   "in_view_of_all_three_pct", "in_view_of_two_pct", "plane_distance_min_m",
///   "plane_distance_max_m", "error_gain" } } }.
nlohmann::json GeometryPreviewJson(const GeometryPreview& preview);

}  // namespace trigait::harness
