#include "fusion/trilateration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/random.h"

namespace trigait::fusion {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::uint64_t kSeed = 20240611;

// R_WC of a horizontal camera with heading yaw (from +x toward +y) in a z-up frame: the same
// convention as rig/rig_geometry.h (x_C image right, y_C down, z_C the optical axis).
Eigen::Matrix3d HorizontalCameraRotation(double yaw_rad) {
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  Eigen::Matrix3d R_WC;
  R_WC.col(0) = Eigen::Vector3d(s, -c, 0.0);
  R_WC.col(1) = Eigen::Vector3d(0.0, 0.0, -1.0);
  R_WC.col(2) = Eigen::Vector3d(c, s, 0.0);
  return R_WC;
}

// The exact reading a camera at (R_WC, p_WC) takes of p_W (D, theta_1 right, theta_2 up).
SensorReading ReadingOf(const Eigen::Matrix3d& R_WC, const Eigen::Vector3d& p_WC,
                        const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d p_C = R_WC.transpose() * (p_W - p_WC);
  return SensorReading{p_C.z(), std::atan(p_C.x() / p_C.z()), std::atan(-p_C.y() / p_C.z())};
}

// The paper's y as printed in Eq. 4 (kept here only to compare against).
double PaperPrintedY(const TrilaterationFrame& f, const std::array<double, 3>& r) {
  const double x2 = f.x2_m, x3 = f.x3_m, y3 = f.y3_m;
  const double r1s = r[0] * r[0], r2s = r[1] * r[1], r3s = r[2] * r[2];
  return (r1s - r3s + x2 * x2 + y3 * y3 - x3 * (r1s - r2s + x2 * x2) / x2) / (2.0 * y3);
}

std::array<double, 3> RangesTo(const TrilaterationFrame& f, const Eigen::Vector3d& p) {
  return {p.norm(), (p - Eigen::Vector3d(f.x2_m, 0, 0)).norm(),
          (p - Eigen::Vector3d(f.x3_m, f.y3_m, 0)).norm()};
}

Expected<TrilaterationFrame> FrameFromVertices(double x2, double x3, double y3) {
  return MakeTrilaterationFrame(x2, std::hypot(x3, y3), std::hypot(x3 - x2, y3));
}

TEST(MakeTrilaterationFrameTest, RecoversVerticesOfRandomTrianglesIncludingObtuse) {
  core::Rng rng(kSeed);
  int negative_x3_out = 0;
  for (int i = 0; i < 2000; ++i) {
    const double x2 = rng.Uniform(0.5, 10.0);
    const double x3 = rng.Uniform(-5.0, 15.0);
    const double y3 = rng.Uniform(0.2, 10.0);
    const auto frame = FrameFromVertices(x2, x3, y3);
    ASSERT_TRUE(frame.has_value()) << "seed " << kSeed << " i " << i;
    EXPECT_NEAR(frame.value().x2_m, x2, 1e-12);
    EXPECT_NEAR(frame.value().x3_m, x3, 1e-11) << "seed " << kSeed << " i " << i;
    EXPECT_NEAR(frame.value().y3_m, y3, 1e-11) << "seed " << kSeed << " i " << i;
    if (frame.value().x3_m < 0.0) ++negative_x3_out;
  }
  // The signed law of cosines matters: the frame puts k3 at x < 0 for an obtuse angle at k1,
  // where the paper's sqrt(l13^2 - y3^2) would give +|x3|. x3 ~ U(-5, 15): a quarter of the
  // 2000 draws, 500 expected (binomial sd 19); a code that loses the sign gives 0.
  EXPECT_GT(negative_x3_out, 400);
}

TEST(MakeTrilaterationFrameTest, PaperIsoscelesRig) {
  // Base 3 m, height 4.6 m (PAPER.md: an isosceles triangle 4.6 m high).
  const double half = 1.5, height = 4.6;
  const auto frame =
      MakeTrilaterationFrame(3.0, std::hypot(half, height), std::hypot(half, height));
  ASSERT_TRUE(frame.has_value());
  EXPECT_NEAR(frame.value().x3_m, 1.5, 1e-12);
  EXPECT_NEAR(frame.value().y3_m, 4.6, 1e-12);
}

TEST(MakeTrilaterationFrameTest, RejectsDegenerateAndInvalidTriangles) {
  // Collinear: 3 + 4 = 7, and nearly collinear (height 1e-12 m over a 5 m base).
  EXPECT_EQ(MakeTrilaterationFrame(3.0, 4.0, 7.0).error(), FusionError::kDegenerateGeometry);
  EXPECT_EQ(MakeTrilaterationFrame(7.0, 3.0, 4.0).error(), FusionError::kDegenerateGeometry);
  EXPECT_EQ(FrameFromVertices(5.0, 2.0, 1e-12).error(), FusionError::kDegenerateGeometry);
  // Triangle inequality violated.
  EXPECT_EQ(MakeTrilaterationFrame(1.0, 1.0, 3.0).error(), FusionError::kDegenerateGeometry);
  // Coincident sensors (k1 = k3, and all three at one point).
  EXPECT_EQ(MakeTrilaterationFrame(5.0, 0.0, 5.0).error(), FusionError::kDegenerateGeometry);
  EXPECT_EQ(MakeTrilaterationFrame(0.0, 0.0, 0.0).error(), FusionError::kDegenerateGeometry);
  // Negative lengths, non-finite lengths.
  EXPECT_EQ(MakeTrilaterationFrame(-3.0, 4.0, 5.0).error(), FusionError::kInvalidReading);
  EXPECT_EQ(MakeTrilaterationFrame(3.0, kNaN, 5.0).error(), FusionError::kNonFiniteInput);
  EXPECT_EQ(MakeTrilaterationFrame(3.0, 4.0, kInf).error(), FusionError::kNonFiniteInput);
  // A thin but real triangle still works (height 1 mm over 5 m: ratio 4e-5 > 1e-9).
  const auto thin = FrameFromVertices(5.0, 2.0, 1e-3);
  ASSERT_TRUE(thin.has_value());
  EXPECT_NEAR(thin.value().y3_m, 1e-3, 1e-12);
  EXPECT_NEAR(thin.value().x3_m, 2.0, 1e-9);
}

TEST(TrilaterateRangesTest, ExactForRandomTrianglesAndTargetsOnBothSides) {
  core::Rng rng(kSeed + 1);
  int below_plane = 0;
  for (int i = 0; i < 3000; ++i) {
    const auto frame =
        FrameFromVertices(rng.Uniform(1.0, 10.0), rng.Uniform(-5.0, 15.0), rng.Uniform(1.0, 10.0));
    ASSERT_TRUE(frame.has_value());
    const bool positive = rng.Bernoulli(0.5);
    const double z_abs = rng.Uniform(0.1, 5.0);
    const Eigen::Vector3d p(rng.Uniform(-5.0, 15.0), rng.Uniform(-5.0, 15.0),
                            positive ? z_abs : -z_abs);
    const auto result = TrilaterateRanges(frame.value(), RangesTo(frame.value(), p),
                                          positive ? PlaneSide::kPositiveZ : PlaneSide::kNegativeZ);
    ASSERT_TRUE(result.has_value()) << "seed " << kSeed + 1 << " i " << i;
    EXPECT_LT((result.value() - p).norm(), 1e-9) << "seed " << kSeed + 1 << " i " << i;
    if (result.value().z() < 0.0) ++below_plane;
  }
  // The outputs cover both signs of Eq. 4's z, so the check above held on both sides: about
  // half the 3000 are below the plane (binomial sd 27, bounds 7 sd).
  EXPECT_GT(below_plane, 1300);
  EXPECT_LT(below_plane, 1700);
}

TEST(TrilaterateRangesTest, WrongSideGivesTheMirrorImage) {
  const auto frame = FrameFromVertices(3.0, 1.5, 4.6);
  ASSERT_TRUE(frame.has_value());
  const Eigen::Vector3d p(0.9, 4.0, 0.4);
  const auto mirrored =
      TrilaterateRanges(frame.value(), RangesTo(frame.value(), p), PlaneSide::kNegativeZ);
  ASSERT_TRUE(mirrored.has_value());
  EXPECT_LT((mirrored.value() - Eigen::Vector3d(0.9, 4.0, -0.4)).norm(), 1e-9);
}

TEST(TrilaterateRangesTest, PointsOnThePlaneAreNotRejectedForRounding) {
  core::Rng rng(kSeed + 2);
  for (int i = 0; i < 1000; ++i) {
    const auto frame =
        FrameFromVertices(rng.Uniform(1.0, 10.0), rng.Uniform(-5.0, 15.0), rng.Uniform(1.0, 10.0));
    ASSERT_TRUE(frame.has_value());
    const Eigen::Vector3d p(rng.Uniform(-5.0, 15.0), rng.Uniform(-5.0, 15.0), 0.0);
    const auto result =
        TrilaterateRanges(frame.value(), RangesTo(frame.value(), p), PlaneSide::kPositiveZ);
    ASSERT_TRUE(result.has_value()) << "seed " << kSeed + 2 << " i " << i;
    // z = sqrt(rounding) on the plane: of order sqrt(1e-16) * r.
    EXPECT_LT((result.value() - p).norm(), 1e-5);
  }
}

TEST(TrilaterateRangesTest, NegativeRadicandIsAFailureNotAClamp) {
  const auto frame = FrameFromVertices(4.0, 2.0, 3.0);
  ASSERT_TRUE(frame.has_value());
  // r1 + r2 < x2: spheres 1 and 2 do not meet.
  auto result = TrilaterateRanges(frame.value(), {1.0, 1.0, 3.0}, PlaneSide::kPositiveZ);
  EXPECT_EQ(result.error(), FusionError::kNegativeRadicand);
  // A point on the plane with r1 shortened by 1 mm (noise): radicand about -2 r1 * 1e-3.
  const Eigen::Vector3d p(2.0, 1.0, 0.0);
  auto ranges = RangesTo(frame.value(), p);
  ranges[0] -= 1e-3;
  result = TrilaterateRanges(frame.value(), ranges, PlaneSide::kPositiveZ);
  EXPECT_EQ(result.error(), FusionError::kNegativeRadicand);
}

TEST(TrilaterateRangesTest, RejectsBadInputs) {
  const TrilaterationFrame good = FrameFromVertices(3.0, 1.5, 4.6).value();
  const std::array<double, 3> ranges = {4.0, 4.0, 4.0};
  EXPECT_EQ(TrilaterateRanges(good, {4.0, kNaN, 4.0}, PlaneSide::kPositiveZ).error(),
            FusionError::kNonFiniteInput);
  EXPECT_EQ(TrilaterateRanges(good, {4.0, 4.0, -kInf}, PlaneSide::kPositiveZ).error(),
            FusionError::kNonFiniteInput);
  EXPECT_EQ(TrilaterateRanges(good, {0.0, 4.0, 4.0}, PlaneSide::kPositiveZ).error(),
            FusionError::kInvalidReading);
  EXPECT_EQ(TrilaterateRanges(good, {4.0, -1.0, 4.0}, PlaneSide::kPositiveZ).error(),
            FusionError::kInvalidReading);
  // A frame not made by MakeTrilaterationFrame: no area, or NaN.
  EXPECT_EQ(
      TrilaterateRanges(TrilaterationFrame{3.0, 1.0, 0.0}, ranges, PlaneSide::kPositiveZ).error(),
      FusionError::kDegenerateGeometry);
  EXPECT_EQ(
      TrilaterateRanges(TrilaterationFrame{0.0, 1.0, 1.0}, ranges, PlaneSide::kPositiveZ).error(),
      FusionError::kDegenerateGeometry);
  EXPECT_EQ(
      TrilaterateRanges(TrilaterationFrame{3.0, kNaN, 1.0}, ranges, PlaneSide::kPositiveZ).error(),
      FusionError::kNonFiniteInput);
  // Overflow: squares of 1e200 are infinite.
  EXPECT_EQ(TrilaterateRanges(good, {1e200, 1e200, 1e200}, PlaneSide::kPositiveZ).error(),
            FusionError::kNonFiniteResult);
}

TEST(TrilaterateRangesTest, PrintedPaperYIsWrongUnlessX3EqualsX2) {
  // The paper's isosceles rig: x3 = x2 / 2, so the printed y is off by (x2^2 - x3^2) / (2 y3).
  const TrilaterationFrame iso = FrameFromVertices(3.0, 1.5, 4.6).value();
  const Eigen::Vector3d p(0.915, 4.055, 0.41);
  const auto ranges = RangesTo(iso, p);
  const auto textbook = TrilaterateRanges(iso, ranges, PlaneSide::kPositiveZ);
  ASSERT_TRUE(textbook.has_value());
  EXPECT_NEAR(textbook.value().y(), p.y(), 1e-12);
  const double printed_y = PaperPrintedY(iso, ranges);
  const double expected_offset = (3.0 * 3.0 - 1.5 * 1.5) / (2.0 * 4.6);  // 0.734 m
  EXPECT_NEAR(printed_y - p.y(), expected_offset, 1e-9);
  // With k3 straight above k2 (x3 = x2) the two forms agree.
  const TrilaterationFrame right = FrameFromVertices(3.0, 3.0, 4.6).value();
  const auto ranges_right = RangesTo(right, p);
  EXPECT_NEAR(PaperPrintedY(right, ranges_right), p.y(), 1e-12);
  const auto textbook_right = TrilaterateRanges(right, ranges_right, PlaneSide::kPositiveZ);
  ASSERT_TRUE(textbook_right.has_value());
  EXPECT_NEAR(textbook_right.value().y(), p.y(), 1e-12);
}

TEST(RangeFromReadingTest, MatchesCameraFrameNormAndRejectsBadReadings) {
  core::Rng rng(kSeed + 3);
  for (int i = 0; i < 1000; ++i) {
    const SensorReading reading{rng.Uniform(0.5, 8.0), rng.Uniform(-1.2, 1.2),
                                rng.Uniform(-1.2, 1.2)};
    const auto range = RangeFromReading(reading);
    const auto p_C = PointInCameraFrame(reading);
    ASSERT_TRUE(range.has_value() && p_C.has_value());
    EXPECT_NEAR(range.value(), p_C.value().norm(), 1e-12 * range.value());
  }
  const auto bad = [](SensorReading r) { return RangeFromReading(r).error(); };
  EXPECT_EQ(bad({0.0, 0.1, 0.1}), FusionError::kInvalidReading);
  EXPECT_EQ(bad({-1.0, 0.1, 0.1}), FusionError::kInvalidReading);
  EXPECT_EQ(bad({2.0, kPi / 2, 0.1}), FusionError::kInvalidReading);
  EXPECT_EQ(bad({2.0, 0.1, -kPi / 2}), FusionError::kInvalidReading);
  EXPECT_EQ(bad({2.0, 2.0, 0.1}), FusionError::kInvalidReading);
  EXPECT_EQ(bad({kNaN, 0.1, 0.1}), FusionError::kNonFiniteInput);
  EXPECT_EQ(bad({2.0, kInf, 0.1}), FusionError::kNonFiniteInput);
  EXPECT_EQ(bad({2.0, 0.1, kNaN}), FusionError::kNonFiniteInput);
  EXPECT_EQ(bad({1e308, 1.5, 0.0}), FusionError::kNonFiniteResult);
  EXPECT_EQ(PointInCameraFrame({0.0, 0.0, 0.0}).error(), FusionError::kInvalidReading);
  EXPECT_EQ(PointInCameraFrame({1.0, kNaN, 0.0}).error(), FusionError::kNonFiniteInput);
}

TEST(PointInCameraFrameTest, SignConventions) {
  // theta_1 > 0: right in the image (+x_C); theta_2 > 0: up (-y_C).
  const auto p_C = PointInCameraFrame({2.0, std::atan(0.5), std::atan(0.25)});
  ASSERT_TRUE(p_C.has_value());
  EXPECT_LT((p_C.value() - Eigen::Vector3d(1.0, -0.5, 2.0)).norm(), 1e-12);
}

// The paper's rig in frame T = W: k1 and k2 on the base facing +y, k3 at the apex facing -y.
struct PaperRig {
  TrilaterationFrame frame = FrameFromVertices(3.0, 1.5, 4.6).value();
  Eigen::Vector3d p_k1{0.0, 0.0, 0.0};
  Eigen::Vector3d p_k2{3.0, 0.0, 0.0};
  Eigen::Vector3d p_k3{1.5, 4.6, 0.0};
  Eigen::Matrix3d R_k1 = HorizontalCameraRotation(kPi / 2);
  Eigen::Matrix3d R_k2 = HorizontalCameraRotation(kPi / 2);
  Eigen::Matrix3d R_k3 = HorizontalCameraRotation(-kPi / 2);
};

TEST(TrilaterateTest, ReadingsOfRandomTargetsGiveTheTargetAndEachSingleSensorPosition) {
  const PaperRig rig;
  core::Rng rng(kSeed + 4);
  for (int i = 0; i < 1000; ++i) {
    // Targets inside the triangle's walking area, above or below the sensor plane.
    const bool positive = rng.Bernoulli(0.5);
    const double z_abs = rng.Uniform(0.1, 1.0);
    const Eigen::Vector3d p(rng.Uniform(0.5, 2.5), rng.Uniform(1.0, 3.6),
                            positive ? z_abs : -z_abs);
    const std::array<SensorReading, 3> readings = {ReadingOf(rig.R_k1, rig.p_k1, p),
                                                   ReadingOf(rig.R_k2, rig.p_k2, p),
                                                   ReadingOf(rig.R_k3, rig.p_k3, p)};
    const auto fused =
        Trilaterate(rig.frame, readings, positive ? PlaneSide::kPositiveZ : PlaneSide::kNegativeZ);
    ASSERT_TRUE(fused.has_value()) << "seed " << kSeed + 4 << " i " << i;
    EXPECT_LT((fused.value() - p).norm(), 1e-9) << "seed " << kSeed + 4 << " i " << i;
    // Each sensor alone (Eq. 8, general form) also gives p exactly.
    for (const auto& [R, p_k, reading] :
         {std::tuple{rig.R_k1, rig.p_k1, readings[0]}, std::tuple{rig.R_k2, rig.p_k2, readings[1]},
          std::tuple{rig.R_k3, rig.p_k3, readings[2]}}) {
      const auto single = SingleSensorPosition(reading, R, p_k);
      ASSERT_TRUE(single.has_value());
      EXPECT_LT((single.value() - p).norm(), 1e-9);
    }
  }
  // A bad reading anywhere fails the whole fusion with its error.
  std::array<SensorReading, 3> readings = {ReadingOf(rig.R_k1, rig.p_k1, {1, 2, 0.5}),
                                           ReadingOf(rig.R_k2, rig.p_k2, {1, 2, 0.5}),
                                           SensorReading{0.0, 0.0, 0.0}};
  EXPECT_EQ(Trilaterate(rig.frame, readings, PlaneSide::kPositiveZ).error(),
            FusionError::kInvalidReading);
  readings[2].depth_m = kNaN;
  EXPECT_EQ(Trilaterate(rig.frame, readings, PlaneSide::kPositiveZ).error(),
            FusionError::kNonFiniteInput);
}

TEST(SingleSensorPositionTest, RejectsBadPoseAndReading) {
  const Eigen::Matrix3d R = HorizontalCameraRotation(kPi / 2);
  const Eigen::Vector3d p(0, 0, 0);
  EXPECT_EQ(SingleSensorPosition({2.0, 0.1, 0.1}, R, Eigen::Vector3d(kNaN, 0, 0)).error(),
            FusionError::kNonFiniteInput);
  Eigen::Matrix3d R_bad = R;
  R_bad(1, 1) = kInf;
  EXPECT_EQ(SingleSensorPosition({2.0, 0.1, 0.1}, R_bad, p).error(), FusionError::kNonFiniteInput);
  EXPECT_EQ(SingleSensorPosition({-2.0, 0.1, 0.1}, R, p).error(), FusionError::kInvalidReading);
  EXPECT_EQ(SingleSensorPosition({2.0, 0.1, kPi}, R, p).error(), FusionError::kInvalidReading);
}

// A reading's angles worked out once give Eq. 2's range and the camera point to the bit (the
// formulas written out here), and the errors in CheckReading's order: a non-finite value
// first, then an angle out of range or a depth <= 0.
TEST(ReadingAnglesTest, GiveTheRangeAndThePointAndTheErrorsInOrder) {
  core::Rng rng(kSeed + 9);
  for (int i = 0; i < 1000; ++i) {
    const double d = rng.Uniform(0.5, 8.0);
    const double t1 = rng.Uniform(-1.2, 1.2);
    const double t2 = rng.Uniform(-1.2, 1.2);
    const auto angles = AnglesOf(t1, t2);
    ASSERT_TRUE(angles);
    EXPECT_EQ(RangeFromAngles(d, angles).value(), std::hypot(d / std::cos(t1), d * std::tan(t2)));
    const Eigen::Vector3d p = PointFromAngles(d, angles).value();
    EXPECT_EQ(p, Eigen::Vector3d(d * std::tan(t1), -d * std::tan(t2), d));
    EXPECT_EQ(RangeFromReading({d, t1, t2}).value(), RangeFromAngles(d, angles).value());
    EXPECT_EQ(PointInCameraFrame({d, t1, t2}).value(), p);
  }
  const double kHalf = kPi / 2;
  EXPECT_EQ(AnglesOf(kNaN, 0.1).error(), FusionError::kNonFiniteInput);
  EXPECT_EQ(AnglesOf(kHalf, kNaN).error(), FusionError::kNonFiniteInput);
  EXPECT_EQ(AnglesOf(0.1, -kHalf).error(), FusionError::kInvalidReading);
  // The depth's non-finiteness before the angles' range; the angles' before the depth's sign.
  EXPECT_EQ(RangeFromAngles(kNaN, AnglesOf(kHalf, 0.0)).error(), FusionError::kNonFiniteInput);
  EXPECT_EQ(RangeFromAngles(-1.0, AnglesOf(kNaN, 0.0)).error(), FusionError::kNonFiniteInput);
  EXPECT_EQ(PointFromAngles(-1.0, AnglesOf(kHalf, 0.0)).error(), FusionError::kInvalidReading);
  EXPECT_EQ(PointFromAngles(0.0, AnglesOf(0.1, 0.1)).error(), FusionError::kInvalidReading);
  EXPECT_EQ(PointFromAngles(kInf, AnglesOf(0.1, 0.1)).error(), FusionError::kNonFiniteInput);
  EXPECT_EQ(RangeFromReading({kNaN, 2.0, 0.0}).error(), FusionError::kNonFiniteInput);
}

// CameraToWorld is SingleSensorPosition's second half: PointInCameraFrame then the pose, to
// the bit; a non-finite point or pose is rejected, an overflowing one too.
TEST(CameraToWorldTest, IsSingleSensorPositionsSecondHalf) {
  const Eigen::Matrix3d R = HorizontalCameraRotation(0.7);
  const Eigen::Vector3d p(1.0, -2.0, 1.35);
  const SensorReading reading{2.5, 0.3, -0.2};
  const auto p_C = PointInCameraFrame(reading);
  ASSERT_TRUE(p_C);
  const auto via_camera = CameraToWorld(p_C.value(), R, p);
  ASSERT_TRUE(via_camera);
  EXPECT_EQ(via_camera.value(), SingleSensorPosition(reading, R, p).value());
  EXPECT_EQ(CameraToWorld(Eigen::Vector3d(kNaN, 0, 1), R, p).error(), FusionError::kNonFiniteInput);
  EXPECT_EQ(CameraToWorld(p_C.value(), R, Eigen::Vector3d(0, kInf, 0)).error(),
            FusionError::kNonFiniteInput);
  EXPECT_EQ(CameraToWorld(Eigen::Vector3d(1.7e308, 1.7e308, 1.7e308), R, p).error(),
            FusionError::kNonFiniteResult);
}

TEST(SingleSensorPositionPaperTest, PrintedRowsAgreeWithGeneralFormUnderDocumentedSigns) {
  const PaperRig rig;
  core::Rng rng(kSeed + 5);
  int k2_differs = 0;
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d p(rng.Uniform(0.2, 2.8), rng.Uniform(0.8, 3.8), rng.Uniform(-1.0, 1.0));
    const SensorReading r1 = ReadingOf(rig.R_k1, rig.p_k1, p);
    const SensorReading r2 = ReadingOf(rig.R_k2, rig.p_k2, p);
    const SensorReading r3 = ReadingOf(rig.R_k3, rig.p_k3, p);
    const auto general1 = SingleSensorPosition(r1, rig.R_k1, rig.p_k1).value();
    const auto general2 = SingleSensorPosition(r2, rig.R_k2, rig.p_k2).value();
    const auto general3 = SingleSensorPosition(r3, rig.R_k3, rig.p_k3).value();
    // Printed O_k1 and O_k3 with this code's theta_1; printed O_k2 with theta_1 negated.
    EXPECT_LT((SingleSensorPositionPaper(r1, rig.p_k1, kPaperK1).value() - general1).norm(), 1e-12);
    EXPECT_LT((SingleSensorPositionPaper(PaperK2Reading(r2), rig.p_k2, kPaperK2).value() - general2)
                  .norm(),
              1e-12);
    EXPECT_LT((SingleSensorPositionPaper(r3, rig.p_k3, kPaperK3).value() - general3).norm(), 1e-12);
    // The facing overload is the geometrically right row for this code's convention.
    EXPECT_LT(
        (SingleSensorPositionPaper(r1, rig.p_k1, PaperSensorFacing::kPositiveY).value() - general1)
            .norm(),
        1e-12);
    EXPECT_LT(
        (SingleSensorPositionPaper(r2, rig.p_k2, PaperSensorFacing::kPositiveY).value() - general2)
            .norm(),
        1e-12);
    EXPECT_LT(
        (SingleSensorPositionPaper(r3, rig.p_k3, PaperSensorFacing::kNegativeY).value() - general3)
            .norm(),
        1e-12);
    // The printed k2 row fed this code's theta_1 mirrors x about k2: it is off by 2 D tan th1.
    const double k2_error =
        (SingleSensorPositionPaper(r2, rig.p_k2, kPaperK2).value() - general2).norm();
    EXPECT_NEAR(k2_error, 2.0 * r2.depth_m * std::abs(std::tan(r2.theta1_rad)), 1e-9);
    if (k2_error > 1e-3) ++k2_differs;
  }
  EXPECT_GT(k2_differs, 900);
}

TEST(SingleSensorPositionPaperTest, PaperTableTargetSeenFromK1) {
  // Table II's target O_o = (915, 4055, 410) mm seen by k1 at the origin facing +y:
  // D = 4.055 m, tan th1 = 0.915 / 4.055, tan th2 = 0.41 / 4.055.
  const SensorReading reading{4.055, std::atan(0.915 / 4.055), std::atan(0.41 / 4.055)};
  const auto o = SingleSensorPositionPaper(reading, Eigen::Vector3d::Zero(), kPaperK1);
  ASSERT_TRUE(o.has_value());
  EXPECT_LT((o.value() - Eigen::Vector3d(0.915, 4.055, 0.41)).norm(), 1e-12);
}

TEST(SingleSensorPositionPaperTest, RejectsBadInput) {
  const Eigen::Vector3d p = Eigen::Vector3d::Zero();
  EXPECT_EQ(SingleSensorPositionPaper({0.0, 0.1, 0.1}, p, kPaperK1).error(),
            FusionError::kInvalidReading);
  EXPECT_EQ(SingleSensorPositionPaper({1.0, kPi / 2, 0.1}, p, kPaperK3).error(),
            FusionError::kInvalidReading);
  EXPECT_EQ(SingleSensorPositionPaper({1.0, 0.1, 0.1}, p, PaperSensorRow{{}, 0}).error(),
            FusionError::kInvalidReading);
  EXPECT_EQ(SingleSensorPositionPaper({1.0, kNaN, 0.1}, p, kPaperK2).error(),
            FusionError::kNonFiniteInput);
  EXPECT_EQ(
      SingleSensorPositionPaper({1.0, 0.1, 0.1}, Eigen::Vector3d(0, kInf, 0), kPaperK2).error(),
      FusionError::kNonFiniteInput);
}

// Exact values and the documented thresholds.

TEST(MakeTrilaterationFrameTest, ThreeFourFiveTriangleIsExact) {
  // k1-k2 3 m, k1-k3 4 m, k2-k3 5 m: a right angle at k1, so k3 = (0, 4). Kahan's product is
  // 12 * 2 * 4 * 6 = 576, twice the area 12, all exact in binary.
  const auto frame = MakeTrilaterationFrame(3.0, 4.0, 5.0);
  ASSERT_TRUE(frame.has_value());
  EXPECT_EQ(frame.value().x2_m, 3.0);
  EXPECT_EQ(frame.value().x3_m, 0.0);
  EXPECT_EQ(frame.value().y3_m, 4.0);
}

TEST(MakeTrilaterationFrameTest, CollinearThresholdIsTheDocumentedAreaRatio) {
  // Sides 1, 1, c: twice the area is c sqrt(1 - c^2 / 4) = c to rounding, the longest side 1,
  // so the ratio is c. Just above kDegenerateAreaRatio (1e-9) is a triangle, just below is not.
  const auto thin = MakeTrilaterationFrame(1.0, 1.0, 2.0 * kDegenerateAreaRatio);
  ASSERT_TRUE(thin.has_value());
  EXPECT_NEAR(thin.value().y3_m, 2.0 * kDegenerateAreaRatio, 1e-20);
  EXPECT_NEAR(thin.value().x3_m, 1.0, 1e-15);
  EXPECT_EQ(MakeTrilaterationFrame(1.0, 1.0, 0.5 * kDegenerateAreaRatio).error(),
            FusionError::kDegenerateGeometry);
}

TEST(MakeTrilaterationFrameTest, OverflowingLengthsAreANonFiniteResult) {
  // Finite lengths whose Heron product overflows (1e200^4).
  EXPECT_EQ(MakeTrilaterationFrame(1e200, 1e200, 1e200).error(), FusionError::kNonFiniteResult);
}

TEST(TrilaterateRangesTest, RadicandToleranceIsTheDocumentedOne) {
  // Frame 3-4-5: x2 = 3, x3 = 0, y3 = 4 (exact). The point (1, 2, 0) has r1^2 = 5, r2^2 = 8,
  // r3^2 = 5; subtracting e from every r^2 keeps x = 1 and y = 2 and makes the radicand -e.
  const TrilaterationFrame frame = MakeTrilaterationFrame(3.0, 4.0, 5.0).value();
  const auto ranges_for = [](double e) {
    return std::array<double, 3>{std::sqrt(5.0 - e), std::sqrt(8.0 - e), std::sqrt(5.0 - e)};
  };
  // -e within kRadicandRoundingTolerance * r1^2 (5e-12): a point on the plane, z exactly 0.
  for (const PlaneSide side : {PlaneSide::kPositiveZ, PlaneSide::kNegativeZ}) {
    const auto on_plane =
        TrilaterateRanges(frame, ranges_for(0.5 * kRadicandRoundingTolerance * 5.0), side);
    ASSERT_TRUE(on_plane.has_value());
    EXPECT_EQ(on_plane.value().z(), 0.0);
    EXPECT_NEAR(on_plane.value().x(), 1.0, 1e-14);
    EXPECT_NEAR(on_plane.value().y(), 2.0, 1e-14);
  }
  // Twice the tolerance: the spheres do not meet.
  EXPECT_EQ(TrilaterateRanges(frame, ranges_for(2.0 * kRadicandRoundingTolerance * 5.0),
                              PlaneSide::kPositiveZ)
                .error(),
            FusionError::kNegativeRadicand);
}

TEST(RangeFromReadingTest, KnownValue) {
  // D = 2, tan th1 = 0.5, tan th2 = 0.25: the point (1, -0.5, 2) in C, range sqrt(5.25).
  const auto range = RangeFromReading({2.0, std::atan(0.5), std::atan(0.25)});
  ASSERT_TRUE(range.has_value());
  EXPECT_NEAR(range.value(), std::sqrt(5.25), 1e-15);
}

TEST(SingleSensorPositionPaperTest, KnownValuesForEachFacing) {
  // D = 2, tan th1 = 0.5, tan th2 = 0.25 from a sensor at (1.5, 4.6, 0).
  const SensorReading reading{2.0, std::atan(0.5), std::atan(0.25)};
  const Eigen::Vector3d p_k(1.5, 4.6, 0.0);
  // Facing -y (k3): x - D tan th1, y - D, z + D tan th2.
  const auto k3 = SingleSensorPositionPaper(reading, p_k, PaperSensorFacing::kNegativeY);
  ASSERT_TRUE(k3.has_value());
  EXPECT_LT((k3.value() - Eigen::Vector3d(0.5, 2.6, 0.5)).norm(), 1e-15);
  // Facing +y (k1): x + D tan th1, y + D, z + D tan th2.
  const auto k1 = SingleSensorPositionPaper(reading, p_k, PaperSensorFacing::kPositiveY);
  ASSERT_TRUE(k1.has_value());
  EXPECT_LT((k1.value() - Eigen::Vector3d(2.5, 6.6, 0.5)).norm(), 1e-15);
  // The printed k2 row: x - D tan th1 facing +y.
  const auto k2 = SingleSensorPositionPaper(reading, p_k, kPaperK2);
  ASSERT_TRUE(k2.has_value());
  EXPECT_LT((k2.value() - Eigen::Vector3d(0.5, 6.6, 0.5)).norm(), 1e-15);
}

TEST(SingleSensorPositionPaperTest, SignHelpers) {
  EXPECT_EQ(PaperSignsForFacing(PaperSensorFacing::kPositiveY).theta1_sign, +1);
  EXPECT_EQ(PaperSignsForFacing(PaperSensorFacing::kPositiveY).facing,
            PaperSensorFacing::kPositiveY);
  EXPECT_EQ(PaperSignsForFacing(PaperSensorFacing::kNegativeY).theta1_sign, -1);
  EXPECT_EQ(PaperSignsForFacing(PaperSensorFacing::kNegativeY).facing,
            PaperSensorFacing::kNegativeY);
  const SensorReading converted = PaperK2Reading({2.0, 0.3, -0.2});
  EXPECT_EQ(converted.depth_m, 2.0);
  EXPECT_EQ(converted.theta1_rad, -0.3);
  EXPECT_EQ(converted.theta2_rad, -0.2);
}

}  // namespace
}  // namespace trigait::fusion
