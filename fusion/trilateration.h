#pragma once
// The paper's geometric trilateration (Yang et al., Eq. 1-4) and single-sensor positions (Eq. 8).
// Frame T (the trilateration frame): k1 at the origin, k2 on +x, k3 in the z = 0 plane at
// y > 0, z = x cross y. Lengths in metres, angles in radians.
#include <Eigen/Core>
#include <array>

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

/// Which side of the sensor plane (z = 0 of frame T) the tracked points are on: the sign of z in
/// Eq. 4. (The paper says "the minus solution would be chosen if all joints are above the
/// plane", which holds only if its z points down; here the side is stated in frame T's own z.)
enum class PlaneSide { kPositiveZ, kNegativeZ };

/// The sensor triangle in frame T, from the three inter-sensor distances (Eq. 1).
struct TrilaterationFrame {
  double x2_m = 0.0;  ///< k2 = (x2, 0, 0), x2 = l12.
  double x3_m = 0.0;  ///< k3 = (x3, y3, 0).
  double y3_m = 0.0;  ///< y3 > 0: twice the triangle's area over l12 (Heron).
};

/// Eq. 1: builds frame T from l12, l13, l23 (metres). y3 is Heron's twice-the-area over l12
/// (in Kahan's cancellation-free form); x3 is the signed law of cosines
/// (l12^2 + l13^2 - l23^2) / (2 l12), not the paper's sqrt(l13^2 - y3^2), which assumes k3 at
/// x >= 0 (an obtuse angle at k1 puts k3 at x3 < 0). Fails with kNonFiniteInput (NaN or
/// infinity), kInvalidReading (a length < 0), or kDegenerateGeometry when the lengths do not
/// form a triangle with area: a length is 0 (coincident sensors), the triangle inequality fails,
/// or twice the area is below kDegenerateAreaRatio times the longest side squared (collinear).
Expected<TrilaterationFrame> MakeTrilaterationFrame(double l12_m, double l13_m, double l23_m);

/// Triangles flatter than this (2 * area / longest_side^2, i.e. roughly the sine of the smallest
/// angle) count as collinear.
inline constexpr double kDegenerateAreaRatio = 1e-9;

/// A radicand r1^2 - x^2 - y^2 in [-kRadicandRoundingTolerance * r1^2, 0) is rounding noise of a
/// point on the plane and is taken as 0; anything more negative is kNegativeRadicand.
inline constexpr double kRadicandRoundingTolerance = 1e-12;

/// The trigonometry of a reading's two angles, worked out once for the functions that take it
/// (a server uses one reading's angles three times: its range, its point, the tracker's point).
struct ReadingAngles {
  double tan_theta1 = 0.0;
  double tan_theta2 = 0.0;
  double cos_theta1 = 1.0;
};

/// The angles' trigonometry; fails with kNonFiniteInput for a non-finite angle, kInvalidReading
/// for |theta_1| or |theta_2| >= pi/2.
Expected<ReadingAngles> AnglesOf(double theta1_rad, double theta2_rad);

/// RangeFromReading with the angles worked out (`angles` = AnglesOf(theta_1, theta_2)): the
/// same value to the bit, and the same error (a non-finite depth first, then the angles', then
/// a depth <= 0).
Expected<double> RangeFromAngles(double depth_m, const Expected<ReadingAngles>& angles);

/// PointInCameraFrame with the angles worked out, like RangeFromAngles.
Expected<Eigen::Vector3d> PointFromAngles(double depth_m, const Expected<ReadingAngles>& angles);

/// Eq. 2: r = sqrt((D / cos theta_1)^2 + (D tan theta_2)^2), the distance sensor-to-point (the
/// norm of PointInCameraFrame). Fails with kNonFiniteInput, or kInvalidReading for D <= 0 or
/// |theta_1| or |theta_2| >= pi/2.
Expected<double> RangeFromReading(const SensorReading& reading);

/// Eq. 3-4: the point at ranges r1, r2, r3 from k1, k2, k3, in frame T, on `side`:
///   x = (r1^2 - r2^2 + x2^2) / (2 x2)
///   y = (r1^2 - r3^2 + x3^2 + y3^2 - 2 x3 x) / (2 y3)   (textbook; the paper prints x2^2 where
///       x3^2 belongs, which is exact only when x3 = +/- x2 -- see trilateration.cc)
///   z = +/- sqrt(r1^2 - x^2 - y^2), + for kPositiveZ.
/// Fails with kNonFiniteInput, kInvalidReading (a range <= 0), kDegenerateGeometry (a frame with
/// x2 <= 0 or y3 <= 0), kNegativeRadicand (the spheres do not meet; see
/// kRadicandRoundingTolerance) or kNonFiniteResult (overflow). Never returns NaN.
Expected<Eigen::Vector3d> TrilaterateRanges(const TrilaterationFrame& frame,
                                            const std::array<double, 3>& ranges_m, PlaneSide side);

/// Eq. 2-4 together: readings of k1, k2, k3 to the point in frame T.
Expected<Eigen::Vector3d> Trilaterate(const TrilaterationFrame& frame,
                                      const std::array<SensorReading, 3>& readings, PlaneSide side);

/// The point a reading describes in the sensor's camera frame C (x right, y down, z along the
/// optical axis): (D tan theta_1, -D tan theta_2, D). Fails like RangeFromReading.
Expected<Eigen::Vector3d> PointInCameraFrame(const SensorReading& reading);

/// Eq. 8 in its general form: the point one sensor sees, in world frame W, given the camera
/// pose (R_WC rotation, p_WC position): p_W = p_WC + R_WC p_C. For k1, k2 facing +y and k3
/// facing -y it reduces to the paper's O_k1, O_k2, O_k3 (see PaperSensorRow for the signs).
/// Fails like PointInCameraFrame, or kNonFiniteInput for a non-finite pose.
Expected<Eigen::Vector3d> SingleSensorPosition(const SensorReading& reading,
                                               const Eigen::Matrix3d& R_WC,
                                               const Eigen::Vector3d& p_WC);

/// The second half of SingleSensorPosition: a camera-frame point p_C (PointInCameraFrame) in
/// world frame W, p_W = p_WC + R_WC p_C. Fails with kNonFiniteInput for a non-finite pose or
/// point, kNonFiniteResult on overflow.
Expected<Eigen::Vector3d> CameraToWorld(const Eigen::Vector3d& p_C, const Eigen::Matrix3d& R_WC,
                                        const Eigen::Vector3d& p_WC);

/// Which way a sensor of the paper's Eq. 8 looks: k1 and k2 face +y (into the triangle from its
/// base), k3 faces -y (from the apex). Its optical axis is horizontal in both cases.
enum class PaperSensorFacing { kPositiveY, kNegativeY };

/// One row of the paper's Eq. 8: the sensor's facing and the sign with which D tan theta_1 enters
/// x, so that the row reads O = (x_k + theta1_sign D tan theta_1, y_k +/- D, z_k + D tan theta_2)
/// (+D facing +y, -D facing -y).
///
/// Sign conventions (worked out from Eq. 8 and checked by tests against SingleSensorPosition):
/// with this code's theta_1 (positive to the image's right) a sensor facing +y has its image right
/// along +x, and one facing -y along -x, so the physically right sign is +1 facing +y and -1
/// facing -y (PaperSignsForFacing). theta_2 is positive up and frame T's z is up for all three
/// (the paper's targets are above the plane with z > 0), hence + D tan theta_2 in every row.
/// The printed rows are then:
///   O_k1 = (D1 tan th11, D1, D1 tan th12)             : facing +y, sign +1 -- this convention.
///   O_k2 = (x_k2 - D2 tan th21, D2, D2 tan th22)      : facing +y, sign -1 -- right only if k2's
///          theta_1 is measured positive to the image's LEFT (toward k1). The paper prints no
///          angles; for its Table II target (x = 915 mm, between k1 at x = 0 and k2) the printed
///          signs make all three theta_1 positive, which suggests it used angle magnitudes.
///   O_k3 = (x_k3 - D3 tan th31, y_k3 - D3, D3 tan th32): facing -y, sign -1 -- this convention.
/// So kPaperK1 and kPaperK3 take readings in this code's convention, kPaperK2 takes a reading
/// whose theta_1 is negated (PaperK2Reading converts).
struct PaperSensorRow {
  PaperSensorFacing facing = PaperSensorFacing::kPositiveY;
  /// +1: x = x_k + D tan theta_1; -1: x = x_k - D tan theta_1.
  int theta1_sign = +1;
};

/// Eq. 8's three rows exactly as printed.
inline constexpr PaperSensorRow kPaperK1{PaperSensorFacing::kPositiveY, +1};
inline constexpr PaperSensorRow kPaperK2{PaperSensorFacing::kPositiveY, -1};
inline constexpr PaperSensorRow kPaperK3{PaperSensorFacing::kNegativeY, -1};

/// The Eq. 8 row that is geometrically right for a sensor facing `facing` when theta_1 follows
/// this code's convention (positive to the image's right): sign +1 facing +y, -1 facing -y.
constexpr PaperSensorRow PaperSignsForFacing(PaperSensorFacing facing) {
  return facing == PaperSensorFacing::kPositiveY
             ? PaperSensorRow{PaperSensorFacing::kPositiveY, +1}
             : PaperSensorRow{PaperSensorFacing::kNegativeY, -1};
}

/// A reading in this code's convention converted to the one the printed k2 row assumes
/// (theta_1 positive to the image's left): theta_1 negated, D and theta_2 unchanged.
constexpr SensorReading PaperK2Reading(const SensorReading& reading) {
  return SensorReading{reading.depth_m, -reading.theta1_rad, reading.theta2_rad};
}

/// Eq. 8 for one row: O = (x_k + s D tan theta_1, y_k +/- D, z_k + D tan theta_2), with
/// s = row.theta1_sign and +D facing +y, -D facing -y; p_k_T is the sensor's position in frame T
/// (the paper has z_k = 0). Fails like PointInCameraFrame, or kInvalidReading if
/// row.theta1_sign is not +1 or -1.
Expected<Eigen::Vector3d> SingleSensorPositionPaper(const SensorReading& reading,
                                                    const Eigen::Vector3d& p_k_T,
                                                    const PaperSensorRow& row);

/// Eq. 8 with the geometrically right row for `facing` (PaperSignsForFacing): equals the printed
/// O_k1 and O_k3, and the printed O_k2 for PaperK2Reading(reading).
Expected<Eigen::Vector3d> SingleSensorPositionPaper(const SensorReading& reading,
                                                    const Eigen::Vector3d& p_k_T,
                                                    PaperSensorFacing facing);

}  // namespace trigait::fusion
