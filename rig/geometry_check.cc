#include "rig/geometry_check.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

namespace trigait::rig {
namespace {

double HorizontalArea(const core::Vec3& a, const core::Vec3& b, const core::Vec3& c) {
  // Half the z component of (b - a) x (c - a).
  return 0.5 * std::abs((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x));
}

}  // namespace

std::string CheckGeometry(const RigGeometry& geometry) {
  std::ostringstream error;
  const auto& sensors = geometry.sensors;
  if (sensors.size() < 3) {
    error << "the rig needs at least 3 sensors, it has " << sensors.size();
    return error.str();
  }
  // Names and finite placements.
  std::set<std::string> names;
  for (const core::SensorPlacement& sensor : sensors) {
    if (sensor.name.empty()) return "a sensor has no name";
    if (!names.insert(sensor.name).second) return "two sensors are named '" + sensor.name + "'";
    const core::ConfigProblems problems = sensor.Problems();
    if (!problems.empty()) {
      return "sensor '" + sensor.name + "': '" + problems.front().field + "' " +
             problems.front().message;
    }
  }
  // One horizontal plane.
  const double plane_z_m = sensors[0].p_WC_m.z;
  for (const core::SensorPlacement& sensor : sensors) {
    if (!(std::abs(sensor.p_WC_m.z - plane_z_m) <= geometry.plane_tolerance_m)) {
      error << "sensors '" << sensors[0].name << "' and '" << sensor.name
            << "' are not on one horizontal plane (heights " << plane_z_m << " m and "
            << sensor.p_WC_m.z << " m; tolerance " << geometry.plane_tolerance_m * 1000 << " mm)";
      return error.str();
    }
  }
  // Pairwise spacing.
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    for (std::size_t j = i + 1; j < sensors.size(); ++j) {
      const double spacing_m = (sensors[i].p_WC_m - sensors[j].p_WC_m).Norm();
      if (spacing_m >= kMaxSensorSpacingM || spacing_m < 0.1) {
        error << "sensors '" << sensors[i].name << "' and '" << sensors[j].name << "' are "
              << spacing_m << " m apart; the rig needs 0.1 m to " << kMaxSensorSpacingM << " m";
        return error.str();
      }
    }
  }
  // The trilateration triangle must have area (1 % of the squared longest side).
  const core::Vec3& k1 = sensors[0].p_WC_m;
  const core::Vec3& k2 = sensors[1].p_WC_m;
  const core::Vec3& k3 = sensors[2].p_WC_m;
  const double longest_m = std::max({(k1 - k2).Norm(), (k1 - k3).Norm(), (k2 - k3).Norm()});
  if (HorizontalArea(k1, k2, k3) < 0.01 * longest_m * longest_m) {
    return "sensors '" + sensors[0].name + "', '" + sensors[1].name + "' and '" + sensors[2].name +
           "' are (nearly) collinear: trilateration needs a triangle";
  }
  return "";
}

}  // namespace trigait::rig
