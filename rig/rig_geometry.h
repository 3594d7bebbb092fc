#pragma once
// Where the rig's sensors are: the calibration every part of the rig and the simulation share.
// World frame W: z up, metres. The sensors' optical centres lie on one horizontal plane (the
// paper's rig); each camera has a heading (yaw) and may be tilted (pitch, roll). The
// trilateration uses ranges only, so tilt does not enter it; the single-sensor positions and
// what each camera sees do.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/vec3.h"

namespace trigait::rig {

/// Which side of the sensor plane the tracked points are on (the paper's choice of the sign
/// of z = +/- sqrt(r1^2 - x^2 - y^2)).
enum class PointSide { kAbovePlane, kBelowPlane };

/// The rig: its sensors in the paper's order (k1, k2, k3, ...) and the side of the plane.
struct RigGeometry {
  std::vector<core::SensorPlacement> sensors;
  PointSide point_side = PointSide::kBelowPlane;
  /// How far the sensors may be off one horizontal plane, m (rig/geometry_check.h): 1 mm for
  /// taped positions; a calibrated rig's heights are measured (the trilateration uses the plane
  /// through k1, k2 and k3 in any case).
  double plane_tolerance_m = 0.001;
};

}  // namespace trigait::rig

namespace trigait::rig {

/// Checks that `geometry` can be trilaterated: at least 3 sensors, finite positions, all on
/// one horizontal plane (heights within 1 mm), every pair less than 10 m apart (the paper) and
/// more than 1 mm apart, the first three not collinear (the triangle's height over k1-k2 at
/// least 1 mm). (k3 may lie behind k1 along k1->k2: fusion's frame uses the signed x3.)
/// Throws std::invalid_argument naming the sensors at fault.
void ValidateRigGeometry(const RigGeometry& geometry);

/// R_WC of a placement (core::CameraRotation) as an Eigen matrix, for the fusion math.
Eigen::Matrix3d CameraRotationMatrix(const core::SensorPlacement& placement);

/// Distance between sensors i and j of `geometry`, metres.
double SensorDistance(const RigGeometry& geometry, int i, int j);

/// The trilateration frame T of the first three sensors, in W: origin at k1, x toward k2, y
/// toward k3's side within the sensor plane, z = x cross y (world up or down).
struct PlaneFrame {
  core::Vec3 p_WT_m;         ///< Origin (k1's position).
  core::Vec3 x_W, y_W, z_W;  ///< T's unit axes expressed in W.
  /// p_W = p_WT + R_WT p_T.
  core::Vec3 ToWorld(const core::Vec3& p_T_m) const;
  /// p_T = R_WT^T (p_W - p_WT).
  core::Vec3 ToFrame(const core::Vec3& p_W_m) const;
};
/// Builds T from the first three sensors (call ValidateRigGeometry first).
PlaneFrame MakePlaneFrame(const RigGeometry& geometry);
/// True if the points are on T's +z side (T's z axis points to the side the geometry names).
bool PointsOnPositiveZ(const RigGeometry& geometry, const PlaneFrame& frame);

}  // namespace trigait::rig
