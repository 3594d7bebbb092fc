#include "fusion/trilateration.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <numbers>
#include <optional>

namespace trigait::fusion {
namespace {

constexpr double kHalfPi = std::numbers::pi / 2.0;

bool AllFinite(std::initializer_list<double> values) {
  return std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
}

// Checks a reading: finite, D > 0, both angles strictly inside (-pi/2, pi/2).
std::optional<FusionError> CheckReading(const SensorReading& reading) {
  if (!AllFinite({reading.depth_m, reading.theta1_rad, reading.theta2_rad})) {
    return FusionError::kNonFiniteInput;
  }
  if (reading.depth_m <= 0.0 || std::abs(reading.theta1_rad) >= kHalfPi ||
      std::abs(reading.theta2_rad) >= kHalfPi) {
    return FusionError::kInvalidReading;
  }
  return std::nullopt;
}

Expected<Eigen::Vector3d> FiniteOrError(const Eigen::Vector3d& p) {
  if (!p.allFinite()) return FusionError::kNonFiniteResult;
  return p;
}

}  // namespace

Expected<TrilaterationFrame> MakeTrilaterationFrame(double l12_m, double l13_m, double l23_m) {
  // Inputs: finite and not negative.
  if (!AllFinite({l12_m, l13_m, l23_m})) return FusionError::kNonFiniteInput;
  if (l12_m < 0.0 || l13_m < 0.0 || l23_m < 0.0) return FusionError::kInvalidReading;
  // A zero length: two sensors at one place.
  if (l12_m == 0.0 || l13_m == 0.0 || l23_m == 0.0) return FusionError::kDegenerateGeometry;

  // Heron's formula in Kahan's form ("Miscalculating Area and Angles of a Needle-like
  // Triangle", 2014): with a >= b >= c, 16 A^2 = (a+(b+c)) (c-(a-b)) (c+(a-b)) (a+(b-c)).
  // It equals 16 S1 (S1-a)(S1-b)(S1-c) of Eq. 1 but keeps its accuracy for thin triangles;
  // a negative product means the triangle inequality fails.
  double sides[3] = {l12_m, l13_m, l23_m};
  std::sort(sides, sides + 3, [](double u, double v) { return u > v; });
  const double a = sides[0];
  const double b = sides[1];
  const double c = sides[2];
  const double product = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
  if (!std::isfinite(product)) return FusionError::kNonFiniteResult;
  if (product <= 0.0) return FusionError::kDegenerateGeometry;
  const double twice_area = 0.5 * std::sqrt(product);
  // Collinear within rounding: the triangle is flatter than kDegenerateAreaRatio.
  if (twice_area < kDegenerateAreaRatio * a * a) return FusionError::kDegenerateGeometry;

  // Eq. 1: y3 = 2 A / l12. x3 by the signed law of cosines, l23^2 = l12^2 + l13^2 - 2 l12 x3,
  // instead of the paper's sqrt(l13^2 - y3^2), which loses the sign when the angle at k1 is
  // obtuse (k3 at x < 0).
  TrilaterationFrame frame;
  frame.x2_m = l12_m;
  frame.y3_m = twice_area / l12_m;
  frame.x3_m = (l12_m * l12_m + l13_m * l13_m - l23_m * l23_m) / (2.0 * l12_m);
  if (!AllFinite({frame.x3_m, frame.y3_m})) return FusionError::kNonFiniteResult;
  return frame;
}

Expected<ReadingAngles> AnglesOf(double theta1_rad, double theta2_rad) {
  if (!std::isfinite(theta1_rad) || !std::isfinite(theta2_rad)) return FusionError::kNonFiniteInput;
  if (std::abs(theta1_rad) >= kHalfPi || std::abs(theta2_rad) >= kHalfPi) {
    return FusionError::kInvalidReading;
  }
  return ReadingAngles{std::tan(theta1_rad), std::tan(theta2_rad), std::cos(theta1_rad)};
}

namespace {

// A reading's error (CheckReading's, in its order) from its depth and its angles' result.
std::optional<FusionError> ReadingError(double depth_m, const Expected<ReadingAngles>& angles) {
  if (!std::isfinite(depth_m)) return FusionError::kNonFiniteInput;
  if (!angles) return angles.error();
  if (depth_m <= 0.0) return FusionError::kInvalidReading;
  return std::nullopt;
}

}  // namespace

Expected<double> RangeFromAngles(double depth_m, const Expected<ReadingAngles>& angles) {
  if (const auto error = ReadingError(depth_m, angles)) return *error;
  // Eq. 2: r = sqrt((D / cos th1)^2 + (D tan th2)^2) = |(D tan th1, -D tan th2, D)|.
  const double along = depth_m / angles.value().cos_theta1;
  const double vertical = depth_m * angles.value().tan_theta2;
  const double range = std::hypot(along, vertical);
  if (!std::isfinite(range) || range <= 0.0) return FusionError::kNonFiniteResult;
  return range;
}

Expected<Eigen::Vector3d> PointFromAngles(double depth_m, const Expected<ReadingAngles>& angles) {
  if (const auto error = ReadingError(depth_m, angles)) return *error;
  // C: x right, y down, z along the optical axis; theta_1 positive right, theta_2 positive up.
  const double d = depth_m;
  return FiniteOrError(
      Eigen::Vector3d(d * angles.value().tan_theta1, -d * angles.value().tan_theta2, d));
}

Expected<double> RangeFromReading(const SensorReading& reading) {
  return RangeFromAngles(reading.depth_m, AnglesOf(reading.theta1_rad, reading.theta2_rad));
}

Expected<Eigen::Vector3d> TrilaterateRanges(const TrilaterationFrame& frame,
                                            const std::array<double, 3>& ranges_m, PlaneSide side) {
  // Inputs: a frame with area, positive finite ranges.
  const double x2 = frame.x2_m;
  const double x3 = frame.x3_m;
  const double y3 = frame.y3_m;
  const double r1 = ranges_m[0];
  const double r2 = ranges_m[1];
  const double r3 = ranges_m[2];
  if (!AllFinite({x2, x3, y3, r1, r2, r3})) return FusionError::kNonFiniteInput;
  if (x2 <= 0.0 || y3 <= 0.0) return FusionError::kDegenerateGeometry;
  if (r1 <= 0.0 || r2 <= 0.0 || r3 <= 0.0) return FusionError::kInvalidReading;

  // Eq. 4, x: sphere 1 minus sphere 2.
  const double x = (r1 * r1 - r2 * r2 + x2 * x2) / (2.0 * x2);

  // Eq. 4, y: sphere 1 minus sphere 3 gives r1^2 - r3^2 = 2 x3 x - x3^2 + 2 y3 y - y3^2, so
  //   y = (r1^2 - r3^2 + x3^2 + y3^2 - 2 x3 x) / (2 y3)   (implemented, exact).
  // The paper prints (r1^2 - r3^2 + x2^2 + y3^2 - x3 (r1^2 - r2^2 + x2^2) / x2) / (2 y3); since
  // x3 (r1^2 - r2^2 + x2^2) / x2 = 2 x3 x, it differs from the above by (x2^2 - x3^2) / (2 y3):
  // a typo (x2^2 for x3^2) that is harmless only when x3 = +/- x2. For the paper's isosceles
  // rig (x3 = x2 / 2) it would move y by 3 x2^2 / (8 y3), metres; tests show both.
  const double y = (r1 * r1 - r3 * r3 + x3 * x3 + y3 * y3 - 2.0 * x3 * x) / (2.0 * y3);

  // Eq. 4, z: z = +/- sqrt(r1^2 - x^2 - y^2). A radicand negative only by rounding is a point on
  // the plane; a really negative one means the spheres do not meet (noise, or a point near the
  // plane): no answer rather than a clamped one.
  double radicand = r1 * r1 - x * x - y * y;
  if (!AllFinite({x, y, radicand})) return FusionError::kNonFiniteResult;
  if (radicand < 0.0) {
    if (radicand < -kRadicandRoundingTolerance * r1 * r1) return FusionError::kNegativeRadicand;
    radicand = 0.0;
  }
  const double z_magnitude = std::sqrt(radicand);
  const double z = side == PlaneSide::kPositiveZ ? z_magnitude : -z_magnitude;
  return FiniteOrError(Eigen::Vector3d(x, y, z));
}

Expected<Eigen::Vector3d> Trilaterate(const TrilaterationFrame& frame,
                                      const std::array<SensorReading, 3>& readings,
                                      PlaneSide side) {
  // Eq. 2 for each sensor, then Eq. 3-4.
  std::array<double, 3> ranges_m{};
  for (std::size_t i = 0; i < 3; ++i) {
    const Expected<double> range = RangeFromReading(readings[i]);
    if (!range) return range.error();
    ranges_m[i] = range.value();
  }
  return TrilaterateRanges(frame, ranges_m, side);
}

Expected<Eigen::Vector3d> PointInCameraFrame(const SensorReading& reading) {
  return PointFromAngles(reading.depth_m, AnglesOf(reading.theta1_rad, reading.theta2_rad));
}

Expected<Eigen::Vector3d> SingleSensorPosition(const SensorReading& reading,
                                               const Eigen::Matrix3d& R_WC,
                                               const Eigen::Vector3d& p_WC) {
  if (!R_WC.allFinite() || !p_WC.allFinite()) return FusionError::kNonFiniteInput;
  const Expected<Eigen::Vector3d> p_C = PointInCameraFrame(reading);
  if (!p_C) return p_C.error();
  return CameraToWorld(p_C.value(), R_WC, p_WC);
}

Expected<Eigen::Vector3d> CameraToWorld(const Eigen::Vector3d& p_C, const Eigen::Matrix3d& R_WC,
                                        const Eigen::Vector3d& p_WC) {
  if (!p_C.allFinite() || !R_WC.allFinite() || !p_WC.allFinite()) {
    return FusionError::kNonFiniteInput;
  }
  // p_W = p_WC + R_WC p_C.
  return FiniteOrError(p_WC + R_WC * p_C);
}

Expected<Eigen::Vector3d> SingleSensorPositionPaper(const SensorReading& reading,
                                                    const Eigen::Vector3d& p_k_T,
                                                    const PaperSensorRow& row) {
  if (!p_k_T.allFinite()) return FusionError::kNonFiniteInput;
  if (row.theta1_sign != 1 && row.theta1_sign != -1) return FusionError::kInvalidReading;
  if (const auto error = CheckReading(reading)) return *error;
  // Eq. 8: O = (x_k + s D tan th1, y_k +/- D, z_k + D tan th2).
  const double d = reading.depth_m;
  const double s = static_cast<double>(row.theta1_sign);
  const double y_step = row.facing == PaperSensorFacing::kPositiveY ? d : -d;
  return FiniteOrError(Eigen::Vector3d(p_k_T.x() + s * d * std::tan(reading.theta1_rad),
                                       p_k_T.y() + y_step,
                                       p_k_T.z() + d * std::tan(reading.theta2_rad)));
}

Expected<Eigen::Vector3d> SingleSensorPositionPaper(const SensorReading& reading,
                                                    const Eigen::Vector3d& p_k_T,
                                                    PaperSensorFacing facing) {
  return SingleSensorPositionPaper(reading, p_k_T, PaperSignsForFacing(facing));
}

}  // namespace trigait::fusion
