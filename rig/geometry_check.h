#pragma once
#include <string>

#include "rig/rig_geometry.h"

namespace trigait::rig {

/// The largest distance between two sensors the rig supports (the paper: every pair < 10 m,
/// beyond which a Kinect can hardly track a body).
inline constexpr double kMaxSensorSpacingM = 10.0;
/// How far off one horizontal plane the sensors may be (the trilateration assumes z = 0 for all).
inline constexpr double kPlaneToleranceM = 0.001;
/// ... and for a rig whose heights come from a calibration (rig.calibration): the plane
/// through k1, k2, k3 may then be tilted up to ~5 deg over a 5 m rig.
inline constexpr double kCalibratedPlaneToleranceM = 0.5;

/// Checks that a rig geometry can be trilaterated: at least three sensors with distinct names,
/// finite positions, all on one horizontal plane, the first three not collinear, every pair
/// closer than kMaxSensorSpacingM and farther apart than 0.1 m, each placement without
/// Problems(). Returns ""
/// when usable, else a message naming the sensors concerned.
std::string CheckGeometry(const RigGeometry& geometry);

}  // namespace trigait::rig
