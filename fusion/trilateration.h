#pragma once
// The paper's geometric trilateration (Yang et al., Eq. 1-4) and single-sensor positions (Eq. 8).
// Frame T (the trilateration frame): k1 at the origin, k2 on +x, k3 in the z = 0 plane at
// y > 0, z = x cross y. Lengths in metres, angles in radians.
#include <array>

#include <Eigen/Core>

#include "fusion/expected.h"

namespace trigait::fusion {

/// What one sensor measures of one point (the paper's D, theta_1, theta_2).
struct SensorReading {
  /// D: distance from the point to the sensor's vertical image plane (the depth), metres, > 0.
  double depth_m = 0.0;
  /// theta_1: horizontal angle of the point off the optical axis, positive to the image's right.
  double theta1_rad = 0.0;
  /// theta_2: vertical angle of the point off the optical axis, positive up.
  double theta2_rad = 0.0;
};

/// Which side of the sensor plane (z = 0 of frame T) the tracked points are on.
enum class PlaneSide { kPositiveZ, kNegativeZ };

/// The sensor triangle in frame T, from the three inter-sensor distances (Eq. 1).
struct TrilaterationFrame {
  double x2_m = 0.0;  ///< k2 = (x2, 0, 0), x2 = l12.
  double x3_m = 0.0;  ///< k3 = (x3, y3, 0).
  double y3_m = 0.0;  ///< y3 > 0: twice the triangle's area over l12 (Heron).
};

/// Eq. 1: builds frame T from l12, l13, l23 (metres). Fails with kDegenerateGeometry when the
/// lengths do not form a triangle with area (coincident or collinear sensors), kNonFiniteInput
/// or kInvalidReading (a length <= 0).
Expected<TrilaterationFrame> MakeTrilaterationFrame(double l12_m, double l13_m, double l23_m);

/// Eq. 2: r = sqrt((D / cos theta_1)^2 + (D tan theta_2)^2), the distance sensor-to-point.
Expected<double> RangeFromReading(const SensorReading& reading);

/// Eq. 3-4: the point at ranges r1, r2, r3 from k1, k2, k3, in frame T, on `side`.
Expected<Eigen::Vector3d> TrilaterateRanges(const TrilaterationFrame& frame,
                                            const std::array<double, 3>& ranges_m,
                                            PlaneSide side);

/// Eq. 2-4 together: readings of k1, k2, k3 to the point in frame T.
Expected<Eigen::Vector3d> Trilaterate(const TrilaterationFrame& frame,
                                      const std::array<SensorReading, 3>& readings,
                                      PlaneSide side);

/// The point a reading describes in the sensor's camera frame C (x right, y down, z along the
/// optical axis): (D tan theta_1, -D tan theta_2, D).
Expected<Eigen::Vector3d> PointInCameraFrame(const SensorReading& reading);

/// Eq. 8 in its general form: the point one sensor sees, in world frame W, given the camera
/// pose (R_WC rotation, p_WC position). For k1, k2 facing +y and k3 facing -y it reduces to the
/// paper's O_k1, O_k2, O_k3.
Expected<Eigen::Vector3d> SingleSensorPosition(const SensorReading& reading,
                                               const Eigen::Matrix3d& R_WC,
                                               const Eigen::Vector3d& p_WC);

/// Which of the paper's Eq. 8 orientations a sensor has.
enum class PaperSensorFacing { kPositiveY, kNegativeY };

/// Eq. 8 exactly as printed: O = (x_k + s D tan theta_1, y_k + s D, D tan theta_2) with s = +1
/// facing +y (k1, k2 as printed use x_k - D tan theta_1 for k2: see the implementation note).
Expected<Eigen::Vector3d> SingleSensorPositionPaper(const SensorReading& reading,
                                                    const Eigen::Vector3d& p_k_T,
                                                    PaperSensorFacing facing);

}  // namespace trigait::fusion
