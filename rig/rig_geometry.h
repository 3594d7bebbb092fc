#pragma once
// Where the rig's sensors are: the calibration every part of the rig and the simulation share.
// World frame W: z up, metres. Every sensor's optical axis is horizontal (the paper's rig: all
// sensors on one horizontal plane), so a sensor's pose is its position and its yaw.
#include <string>
#include <vector>

#include "core/sensor_frame.h"
#include "core/vec3.h"

namespace trigait::rig {

/// One sensor's placement and camera.
struct SensorPlacement {
  /// The sensor's name in scenarios and results ("k1").
  std::string name;
  /// Position of the depth camera's optical centre in W, metres.
  core::Vec3 p_WC_m;
  /// Heading of the optical axis in W, degrees from +x toward +y.
  double yaw_deg = 90.0;
  core::CameraIntrinsics intrinsics;
};

/// Which side of the sensor plane the tracked points are on (the paper's choice of the sign
/// of z = +/- sqrt(r1^2 - x^2 - y^2)).
enum class PointSide { kAbovePlane, kBelowPlane };

/// The rig: its sensors in the paper's order (k1, k2, k3, ...) and the side of the plane.
struct RigGeometry {
  std::vector<SensorPlacement> sensors;
  PointSide point_side = PointSide::kBelowPlane;
};

/// The camera frame C of a horizontal sensor in W: x right in the image, y down, z along the
/// optical axis. Returns p_W for a point p_C.
core::Vec3 CameraToWorld(const SensorPlacement& sensor, const core::Vec3& p_C_m);
/// Returns p_C for a point p_W (inverse of CameraToWorld).
core::Vec3 WorldToCamera(const SensorPlacement& sensor, const core::Vec3& p_W_m);
/// The columns of R_WC (camera axes in W), row-major 3x3: R[row * 3 + col].
void CameraRotation(const SensorPlacement& sensor, double R_WC[9]);

}  // namespace trigait::rig
