#include "harness/geometry_preview.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "rig/rig_geometry.h"
#include "sim/body_tracker.h"

namespace trigait::harness {

GeometryPreview PreviewGeometry(const Scenario& scenario, sim::World& world,
                                double sample_interval_s) {
  if (!(sample_interval_s > 0.0) || scenario.sensors.size() < 3) {
    throw std::invalid_argument("geometry preview: needs a positive sample interval and 3 sensors");
  }
  GeometryPreview preview;
  preview.sample_interval_s = sample_interval_s;
  const std::size_t sensor_count = scenario.sensors.size();
  std::vector<core::SensorPlacement> true_placements;
  for (const SensorSetup& sensor : scenario.sensors) {
    preview.sensor_names.push_back(sensor.placement.name);
    true_placements.push_back(sensor.TruePlacement());
  }
  // The plane of the calibration, with z toward the side the points are on.
  const rig::RigGeometry geometry = scenario.Geometry();
  const rig::PlaneFrame plane = rig::MakePlaneFrame(geometry);
  const double side = rig::PointsOnPositiveZ(geometry, plane) ? 1.0 : -1.0;
  // View only: the tracker's image and range test from ground truth (ideal mode).
  sim::TrackerConfig view_only = scenario.tracker;
  view_only.mode = sim::TrackerConfig::Mode::kIdeal;

  const std::vector<core::JointId>& joints = world.tracked_points();
  std::vector<std::vector<int>> in_view(joints.size(), std::vector<int>(sensor_count, 0));
  std::vector<int> in_view_of_three(joints.size(), 0);
  std::vector<int> in_view_of_two(joints.size(), 0);
  std::vector<double> distance_min(joints.size(), std::numeric_limits<double>::infinity());
  std::vector<double> distance_max(joints.size(), -std::numeric_limits<double>::infinity());
  std::vector<double> gain_sum(joints.size(), 0.0);
  std::vector<int> gain_count(joints.size(), 0);

  const auto samples =
      static_cast<int>(std::floor(scenario.duration_s / sample_interval_s + 1e-9)) + 1;
  for (int s = 0; s < samples; ++s) {
    const core::TimeNs t_ns = core::SecondsToNs(s * sample_interval_s);
    std::vector<sim::TruePoint> points;
    for (const core::JointId joint : joints) {
      points.push_back({joint, world.TruePointAt(joint, t_ns)});
    }
    // Which sensor sees which point.
    std::vector<std::vector<bool>> sees(joints.size(), std::vector<bool>(sensor_count, false));
    for (std::size_t k = 0; k < sensor_count; ++k) {
      const auto tracked = sim::TrackPoints(points, true_placements[k], {}, view_only);
      for (std::size_t j = 0; j < tracked.size() && j < joints.size(); ++j) {
        sees[j][k] = tracked[j].state != core::TrackingState::kNotTracked;
        in_view[j][k] += sees[j][k] ? 1 : 0;
      }
    }
    for (std::size_t j = 0; j < joints.size(); ++j) {
      if (sees[j][0] && sees[j][1] && sees[j][2]) ++in_view_of_three[j];
      if (std::count(sees[j].begin(), sees[j].end(), true) >= 2) ++in_view_of_two[j];
      // Distance from the plane, and the error gain: mean range / distance.
      const double distance_m = side * plane.ToFrame(points[j].p_W_m).z;
      distance_min[j] = std::min(distance_min[j], distance_m);
      distance_max[j] = std::max(distance_max[j], distance_m);
      if (distance_m > 1e-3) {
        double range_sum_m = 0.0;
        for (std::size_t k = 0; k < 3; ++k)
          range_sum_m += (points[j].p_W_m - geometry.sensors[k].p_WC_m).Norm();
        gain_sum[j] += range_sum_m / 3.0 / distance_m;
        ++gain_count[j];
      }
    }
  }

  // Shares and means.
  preview.samples = samples;
  for (std::size_t j = 0; j < joints.size(); ++j) {
    PointPreview point;
    point.joint = joints[j];
    for (std::size_t k = 0; k < sensor_count; ++k)
      point.in_view_pct.push_back(100.0 * in_view[j][k] / samples);
    point.in_view_of_all_three_pct = 100.0 * in_view_of_three[j] / samples;
    point.in_view_of_two_pct = 100.0 * in_view_of_two[j] / samples;
    point.plane_distance_min_m = distance_min[j];
    point.plane_distance_max_m = distance_max[j];
    point.mean_error_gain = gain_count[j] > 0 ? gain_sum[j] / gain_count[j] : 0.0;
    preview.points.push_back(point);
  }
  return preview;
}

nlohmann::json GeometryPreviewJson(const GeometryPreview& preview) {
  // Rounded like the rest of results.json: shares to 0.01 %, distances to 1 mm.
  const auto round_to = [](double value, double decimals) {
    const double scale = std::pow(10.0, decimals);
    return std::isfinite(value) ? std::round(value * scale) / scale : 0.0;
  };
  nlohmann::json points = nlohmann::json::object();
  for (const PointPreview& point : preview.points) {
    nlohmann::json in_view = nlohmann::json::object();
    for (std::size_t k = 0; k < point.in_view_pct.size() && k < preview.sensor_names.size(); ++k)
      in_view[preview.sensor_names[k]] = round_to(point.in_view_pct[k], 2);
    points[std::string(core::JointName(point.joint))] = {
        {"in_view_pct", in_view},
        {"in_view_of_all_three_pct", round_to(point.in_view_of_all_three_pct, 2)},
        {"in_view_of_two_pct", round_to(point.in_view_of_two_pct, 2)},
        {"plane_distance_min_m", round_to(point.plane_distance_min_m, 3)},
        {"plane_distance_max_m", round_to(point.plane_distance_max_m, 3)},
        {"error_gain", round_to(point.mean_error_gain, 2)}};
  }
  return {{"sample_interval_s", preview.sample_interval_s},
          {"samples", preview.samples},
          {"points", points}};
}

std::string GeometryPreviewWarnings(const GeometryPreview& preview) {
  std::ostringstream out;
  char line[256];
  // What the paper's trilateration cannot do in this geometry.
  for (const PointPreview& point : preview.points) {
    const std::string name(core::JointName(point.joint));
    if (point.in_view_of_all_three_pct < 50.0) {
      std::snprintf(line, sizeof line,
                    "warning: %s is in view of all three sensors in only %.1f %% of the scene: "
                    "the trilateration needs all three\n",
                    name.c_str(), point.in_view_of_all_three_pct);
      out << line;
    }
    if (point.plane_distance_min_m < 0.0) {
      std::snprintf(line, sizeof line,
                    "warning: %s reaches %.2f m onto the other side of the sensor plane: the "
                    "paper's sign rule (point_side) puts it on the wrong side there\n",
                    name.c_str(), -point.plane_distance_min_m);
      out << line;
    }
  }
  return out.str();
}

std::string GeometryPreviewTable(const GeometryPreview& preview) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line,
                "geometry preview (ground truth every %.2g s, %d samples; no occlusion):\n",
                preview.sample_interval_s, preview.samples);
  out << line;
  out << "  point       ";
  for (const std::string& name : preview.sensor_names) {
    std::snprintf(line, sizeof line, " %6s", name.c_str());
    out << line;
  }
  out << "  all three  any two  from plane (m)  r/z\n";
  for (const PointPreview& point : preview.points) {
    std::snprintf(line, sizeof line, "  %-12s", std::string(core::JointName(point.joint)).c_str());
    out << line;
    for (const double pct : point.in_view_pct) {
      std::snprintf(line, sizeof line, " %5.1f%%", pct);
      out << line;
    }
    std::snprintf(line, sizeof line, "  %8.1f%%  %6.1f%%  %5.2f to %5.2f  %4.1f\n",
                  point.in_view_of_all_three_pct, point.in_view_of_two_pct,
                  point.plane_distance_min_m, point.plane_distance_max_m, point.mean_error_gain);
    out << line;
  }
  out << "  (in view: in the image and 0.5-4.5 m deep; all three: k1, k2 and k3, the\n"
         "   trilateration's inputs; any two: multiview's; r/z: a range error dr becomes about\n"
         "   (r/z) dr of height error in the paper's trilateration)\n";
  out << GeometryPreviewWarnings(preview);
  return out.str();
}

}  // namespace trigait::harness
