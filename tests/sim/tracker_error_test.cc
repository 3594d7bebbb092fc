#include "sim/tracker_error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace trigait::sim {
namespace {

using core::JointId;
using core::TrackingState;

// A sensor at (0, 0, 1) looking along +y (camera x = world x, camera y = -world z).
core::SensorPlacement Sensor() {
  core::SensorPlacement sensor;
  sensor.name = "t";
  sensor.p_WC_m = {0.0, 0.0, 1.0};
  sensor.yaw_deg = 90.0;
  return sensor;
}

// A standing body `distance_m` in front of the sensor. facing_deg 0: it faces the sensor
// (forward -y, left +x); 90: its left side toward the sensor (left -y, forward -x); 180: its
// back (forward +y). Forward = left x up.
std::vector<TruePoint> Body(double distance_m, double facing_deg = 0.0) {
  const double a = facing_deg * std::numbers::pi / 180.0;
  const core::Vec3 left{std::cos(a), -std::sin(a), 0.0};
  const core::Vec3 centre{0.0, distance_m, 0.0};
  auto at = [&](double side_m, double height_m) {
    return centre + side_m * left + core::Vec3{0.0, 0.0, height_m};
  };
  return {{JointId::kHipLeft, at(0.1, 1.0)},   {JointId::kHipRight, at(-0.1, 1.0)},
          {JointId::kKneeLeft, at(0.1, 0.55)}, {JointId::kKneeRight, at(-0.1, 0.55)},
          {JointId::kAnkleLeft, at(0.1, 0.1)}, {JointId::kAnkleRight, at(-0.1, 0.1)}};
}

TrackerConfig Ideal() {
  TrackerConfig config;
  config.mode = TrackerConfig::Mode::kIdeal;
  return config;
}

// Only the named effect on (enabled, everything else off).
TrackerErrorConfig Only(bool TrackerErrorConfig::*effect) {
  TrackerErrorConfig config;
  config.enabled = true;
  config.offsets = config.jitter = config.inferred = config.outliers = config.swaps =
      config.body_loss = false;
  config.*effect = true;
  return config;
}

std::vector<core::TrackedJoint> Track(const std::vector<TruePoint>& points) {
  return TrackPoints(points, Sensor(), {}, Ideal());
}

// The error of each joint of one frame, in W (metres).
std::vector<core::Vec3> Errors(const TrackerErrorModel& model, std::uint64_t frame,
                               const std::vector<TruePoint>& points,
                               std::vector<core::TrackedJoint>* out = nullptr) {
  std::vector<core::TrackedJoint> joints = Track(points);
  model.Apply(frame, points, Sensor(), joints);
  std::vector<core::Vec3> errors;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    errors.push_back(core::CameraToWorld(Sensor(), joints[i].p_CJ_m) - points[i].p_W_m);
  }
  if (out != nullptr) *out = joints;
  return errors;
}

double StdDev(const std::vector<double>& values) {
  double mean = 0.0;
  for (double v : values) mean += v;
  mean /= static_cast<double>(values.size());
  double sum = 0.0;
  for (double v : values) sum += (v - mean) * (v - mean);
  return std::sqrt(sum / static_cast<double>(values.size() - 1));
}

TEST(TrackerErrorTest, DisabledChangesNothing) {
  TrackerErrorConfig disabled;
  EXPECT_TRUE(disabled.enabled);  // on by default
  disabled.enabled = false;
  const TrackerErrorModel model(disabled, 1, 2);
  const auto points = Body(2.5);
  std::vector<core::TrackedJoint> joints = Track(points);
  const std::vector<core::TrackedJoint> exact = joints;
  model.Apply(7, points, Sensor(), joints);
  ASSERT_EQ(joints.size(), exact.size());
  for (std::size_t i = 0; i < joints.size(); ++i) {
    EXPECT_EQ(joints[i].p_CJ_m, exact[i].p_CJ_m);
    EXPECT_EQ(joints[i].u_px, exact[i].u_px);
    EXPECT_EQ(joints[i].state, exact[i].state);
  }
  EXPECT_EQ(model.CommonOffset(JointId::kHipLeft), core::Vec3{});
}

// The common offset belongs to the subject: the same for every sensor of a run (other sensor
// seeds), another subject seed draws another; over 4000 subjects its per-axis sd is the
// configured one (the sd of an sd estimate from n draws is sd / sqrt(2n) = 1.1 %; bound 5 %).
TEST(TrackerErrorTest, CommonOffsetIsTheSubjectsAndHasTheConfiguredSpread) {
  const TrackerErrorConfig config = Only(&TrackerErrorConfig::offsets);
  const TrackerErrorModel k1(config, 11, 100), k2(config, 11, 200), other(config, 12, 100);
  EXPECT_EQ(k1.CommonOffset(JointId::kKneeLeft), k2.CommonOffset(JointId::kKneeLeft));
  EXPECT_NE(k1.CommonOffset(JointId::kKneeLeft), other.CommonOffset(JointId::kKneeLeft));
  std::vector<double> forward, up;
  for (std::uint64_t subject = 1; subject <= 4000; ++subject) {
    const TrackerErrorModel model(config, subject, 5);
    forward.push_back(model.CommonOffset(JointId::kHipLeft).x * 1e3);
    up.push_back(model.CommonOffset(JointId::kAnkleRight).z * 1e3);
  }
  EXPECT_NEAR(StdDev(forward), config.hip.common_offset_mm, 0.05 * config.hip.common_offset_mm);
  EXPECT_NEAR(StdDev(up), config.ankle.common_offset_mm, 0.05 * config.ankle.common_offset_mm);
}

// The common offset is applied in the body's frame: a body turned by 90 deg shows the same
// offset turned by 90 deg in W; the view offset lies along the sensor's ray.
TEST(TrackerErrorTest, OffsetsAreInTheBodyFrameAndAlongTheRay) {
  TrackerErrorConfig config = Only(&TrackerErrorConfig::offsets);
  config.hip.view_offset_mm = 0.0;
  const TrackerErrorModel model(config, 3, 4);
  const core::Vec3 o = model.CommonOffset(JointId::kHipLeft);
  ASSERT_GT(o.Norm(), 1e-4);
  const core::Vec3 facing = Errors(model, 0, Body(2.5, 0.0))[0];
  // Facing the sensor: forward = -y, left = +x, up = +z.
  EXPECT_NEAR(facing.x, o.y, 1e-9);
  EXPECT_NEAR(facing.y, -o.x, 1e-9);
  EXPECT_NEAR(facing.z, o.z, 1e-9);
  const core::Vec3 turned = Errors(model, 0, Body(2.5, 90.0))[0];
  // Turned: forward = -x, left = -y.
  EXPECT_NEAR(turned.x, -o.x, 1e-9);
  EXPECT_NEAR(turned.y, -o.y, 1e-9);
  EXPECT_NEAR(turned.z, o.z, 1e-9);
  // The view offset alone: parallel to the ray from the sensor to the joint.
  config.hip.common_offset_mm = 0.0;
  config.hip.view_offset_mm = 20.0;
  const TrackerErrorModel view(config, 3, 4);
  const auto points = Body(2.5);
  const core::Vec3 e = Errors(view, 0, points)[0];
  const core::Vec3 ray = points[0].p_W_m - Sensor().p_WC_m;
  ASSERT_GT(e.Norm(), 1e-5);
  EXPECT_NEAR(e.Cross(ray).Norm() / (e.Norm() * ray.Norm()), 0.0, 1e-9);
  // ... and the same in every frame (drawn once per sensor).
  EXPECT_EQ(Errors(view, 0, points)[0], Errors(view, 57, points)[0]);
}

// Jitter statistics over 20000 frames of a still body, frontal, at 2 m and 4 m: across the ray
// sd = jitter_mm_at_2m (d / 2 m) for the joint's range d, along the ray x along_ray_factor,
// lag-1 autocorrelation rho. An AR(1) with rho 0.8 has about n (1 - rho) / (1 + rho) = 2200
// independent samples, so an sd estimate is within 1.5 % (1 sd) and the autocorrelation within
// 0.015: bounds 6 % and 0.05.
TEST(TrackerErrorTest, JitterIsAr1WithTheConfiguredSizes) {
  const TrackerErrorConfig config = Only(&TrackerErrorConfig::jitter);
  const TrackerErrorModel model(config, 1, 9);
  for (const double distance_m : {2.0, 4.0}) {
    const auto points = Body(distance_m);
    // Knee left: the ray is nearly +y; across = x (horizontal), along = y.
    const core::Vec3 ray =
        (1.0 / (points[2].p_W_m - Sensor().p_WC_m).Norm()) * (points[2].p_W_m - Sensor().p_WC_m);
    const core::Vec3 across_h = (1.0 / std::hypot(ray.x, ray.y)) * core::Vec3{ray.y, -ray.x, 0.0};
    std::vector<double> along, across;
    for (std::uint64_t k = 0; k < 20000; ++k) {
      const core::Vec3 e = Errors(model, k, points)[2];
      along.push_back(e.Dot(ray) * 1e3);
      across.push_back(e.Dot(across_h) * 1e3);
    }
    const double range_m = (points[2].p_W_m - Sensor().p_WC_m).Norm();
    const double sigma_mm = config.knee.jitter_mm_at_2m * range_m / 2.0;
    EXPECT_NEAR(StdDev(across), sigma_mm, 0.06 * sigma_mm) << distance_m;
    EXPECT_NEAR(StdDev(along), config.along_ray_factor * sigma_mm,
                0.06 * config.along_ray_factor * sigma_mm)
        << distance_m;
    double lag = 0.0, zero = 0.0;
    for (std::size_t k = 1; k < along.size(); ++k) {
      lag += along[k] * along[k - 1];
      zero += along[k] * along[k];
    }
    EXPECT_NEAR(lag / zero, config.jitter_rho_per_frame, 0.05) << distance_m;
  }
}

// Seen from the side the jitter is (1 + gain / 2) times the frontal one, from behind
// (1 + gain) times, each at the hip's own range (the hip is level with the sensor, so the
// vertical is across the ray; same 6 % bound as above).
TEST(TrackerErrorTest, JitterGrowsAwayFromTheFrontalView) {
  const TrackerErrorConfig config = Only(&TrackerErrorConfig::jitter);
  const TrackerErrorModel model(config, 1, 9);
  auto vertical_sd_per_2m = [&](double facing_deg) {
    const auto points = Body(2.0, facing_deg);
    std::vector<double> vertical;
    for (std::uint64_t k = 0; k < 20000; ++k) {
      vertical.push_back(Errors(model, k, points)[0].z * 1e3);
    }
    return StdDev(vertical) * 2.0 / (points[0].p_W_m - Sensor().p_WC_m).Norm();
  };
  const double frontal = vertical_sd_per_2m(0.0);
  EXPECT_NEAR(frontal, config.hip.jitter_mm_at_2m, 0.06 * config.hip.jitter_mm_at_2m);
  const double side = 1.0 + config.side_view_gain / 2.0;
  const double behind = 1.0 + config.side_view_gain;
  EXPECT_NEAR(vertical_sd_per_2m(90.0), side * config.hip.jitter_mm_at_2m,
              0.06 * side * config.hip.jitter_mm_at_2m);
  EXPECT_NEAR(vertical_sd_per_2m(180.0), behind * config.hip.jitter_mm_at_2m,
              0.06 * behind * config.hip.jitter_mm_at_2m);
}

// A frame's errors depend on its index only, not on which frames were asked for before (the
// simulated sensor renders lazily and re-renders evicted frames).
TEST(TrackerErrorTest, AFramesErrorsDependOnItsIndexOnly) {
  TrackerErrorConfig config;
  config.enabled = true;
  const auto points = Body(3.0, 30.0);
  const TrackerErrorModel a(config, 1, 2), b(config, 1, 2), other_sensor(config, 1, 3);
  for (std::uint64_t k = 0; k < 50; ++k) Errors(a, k, points);
  const auto late = Errors(a, 400, points);
  EXPECT_EQ(late, Errors(b, 400, points));
  EXPECT_NE(late, Errors(other_sensor, 400, points));
  EXPECT_NE(late, Errors(b, 401, points));
}

// Inferred joints move a share `pull` of the way toward their neighbours' mean (exactly, with
// nothing else on) and jitter inferred_jitter_factor times more.
TEST(TrackerErrorTest, InferredJointsArePulledTowardTheirNeighboursAndJitterMore) {
  const TrackerErrorConfig config = Only(&TrackerErrorConfig::inferred);
  const TrackerErrorModel model(config, 1, 2);
  const auto points = Body(2.5);
  std::vector<core::TrackedJoint> joints = Track(points);
  joints[2].state = TrackingState::kInferred;  // knee left: neighbours hip left, ankle left
  model.Apply(0, points, Sensor(), joints);
  const core::Vec3 mean = 0.5 * (points[0].p_W_m + points[4].p_W_m);
  const core::Vec3 expected =
      points[2].p_W_m + config.inferred_neighbour_pull * (mean - points[2].p_W_m);
  EXPECT_NEAR((core::CameraToWorld(Sensor(), joints[2].p_CJ_m) - expected).Norm(), 0.0, 1e-12);
  EXPECT_NEAR((core::CameraToWorld(Sensor(), joints[3].p_CJ_m) - points[3].p_W_m).Norm(), 0.0,
              1e-12);  // tracked: untouched
  // An inferred ankle is drawn toward the other ankle (its leg neighbour, the knee, is most of
  // a shank away).
  std::vector<core::TrackedJoint> ankles = Track(points);
  ankles[5].state = TrackingState::kInferred;  // ankle right: toward ankle left
  model.Apply(0, points, Sensor(), ankles);
  const core::Vec3 toward_left =
      points[5].p_W_m + config.inferred_neighbour_pull * (points[4].p_W_m - points[5].p_W_m);
  EXPECT_NEAR((core::CameraToWorld(Sensor(), ankles[5].p_CJ_m) - toward_left).Norm(), 0.0, 1e-12);

  TrackerErrorConfig jitter = Only(&TrackerErrorConfig::jitter);
  jitter.inferred = true;
  jitter.inferred_neighbour_pull = 0.0;
  const TrackerErrorModel jittery(jitter, 1, 2);
  std::vector<double> tracked_z, inferred_z;
  for (std::uint64_t k = 0; k < 20000; ++k) {
    std::vector<core::TrackedJoint> frame = Track(points);
    frame[2].state = TrackingState::kInferred;
    jittery.Apply(k, points, Sensor(), frame);
    tracked_z.push_back(core::CameraToWorld(Sensor(), frame[3].p_CJ_m).z - points[3].p_W_m.z);
    inferred_z.push_back(core::CameraToWorld(Sensor(), frame[2].p_CJ_m).z - points[2].p_W_m.z);
  }
  EXPECT_NEAR(StdDev(inferred_z) / StdDev(tracked_z), jitter.inferred_jitter_factor,
              0.1 * jitter.inferred_jitter_factor);
}

// Outliers at the configured rate per state, uniform in the ball: over 20000 frames x 6
// joints the tracked rate 1 % is within 0.85-1.15 % (binomial sd 0.03 %), and a uniform ball's
// mean radius is 3 R / 4 (bound 3 %).
TEST(TrackerErrorTest, OutliersComeAtTheirRateUniformInTheBall) {
  const TrackerErrorConfig config = Only(&TrackerErrorConfig::outliers);
  const TrackerErrorModel model(config, 1, 2);
  const auto points = Body(2.5);
  int outliers = 0, draws = 0;
  double radius_sum_mm = 0.0;
  for (std::uint64_t k = 0; k < 20000; ++k) {
    for (const core::Vec3& e : Errors(model, k, points)) {
      ++draws;
      if (e.Norm() > 1e-9) {
        ++outliers;
        radius_sum_mm += e.Norm() * 1e3;
        EXPECT_LE(e.Norm() * 1e3, config.outlier_radius_mm + 1e-6);
      }
    }
  }
  const double rate = static_cast<double>(outliers) / draws;
  EXPECT_GT(rate, 0.0085);
  EXPECT_LT(rate, 0.0115);
  EXPECT_NEAR(radius_sum_mm / outliers, 0.75 * config.outlier_radius_mm,
              0.03 * 0.75 * config.outlier_radius_mm);
}

// Swaps only in side views, in whole windows at the configured rate: 3000 windows at 2 % give
// 60 (binomial sd 7.7; bounds 35-85, over 3 sd); a frontal body is never swapped.
TEST(TrackerErrorTest, LegsSwapInSideViewsOnlyInWholeWindows) {
  const TrackerErrorConfig config = Only(&TrackerErrorConfig::swaps);
  const TrackerErrorModel model(config, 1, 2);
  const auto side = Body(2.5, 90.0);
  const auto frontal = Body(2.5, 0.0);
  const auto window = static_cast<std::uint64_t>(config.window_frames);
  int swapped_windows = 0;
  for (std::uint64_t w = 0; w < 3000; ++w) {
    std::vector<core::TrackedJoint> first, last, front;
    Errors(model, w * window, side, &first);
    Errors(model, w * window + window - 1, side, &last);
    Errors(model, w * window, frontal, &front);
    const bool swapped =
        (core::CameraToWorld(Sensor(), first[0].p_CJ_m) - side[1].p_W_m).Norm() < 1e-9;
    if (swapped) {
      ++swapped_windows;
      // The whole leg pair: knee left reports the right knee, and the right hip the left one.
      EXPECT_NEAR((core::CameraToWorld(Sensor(), first[2].p_CJ_m) - side[3].p_W_m).Norm(), 0.0,
                  1e-9);
      EXPECT_NEAR((core::CameraToWorld(Sensor(), first[1].p_CJ_m) - side[0].p_W_m).Norm(), 0.0,
                  1e-9);
    } else {
      EXPECT_NEAR((core::CameraToWorld(Sensor(), first[0].p_CJ_m) - side[0].p_W_m).Norm(), 0.0,
                  1e-9);
    }
    // The same for every frame of the window.
    EXPECT_EQ(first[0].p_CJ_m, last[0].p_CJ_m) << "window " << w;
    EXPECT_NEAR((core::CameraToWorld(Sensor(), front[0].p_CJ_m) - frontal[0].p_W_m).Norm(), 0.0,
                1e-9);
  }
  EXPECT_GT(swapped_windows, 35);
  EXPECT_LT(swapped_windows, 85);
}

// The body is lost for whole windows at the configured rate: 20000 windows at 0.5 % give 100
// (sd 10; bounds 65-135).
TEST(TrackerErrorTest, TheBodyIsLostForWholeWindowsAtItsRate) {
  const TrackerErrorConfig config = Only(&TrackerErrorConfig::body_loss);
  const TrackerErrorModel model(config, 1, 2);
  const auto points = Body(2.5);
  const auto window = static_cast<std::uint64_t>(config.window_frames);
  int lost = 0;
  for (std::uint64_t w = 0; w < 20000; ++w) {
    const bool first_lost = Errors(model, w * window, points).empty();
    EXPECT_EQ(first_lost, Errors(model, w * window + window - 1, points).empty()) << w;
    if (first_lost) ++lost;
  }
  EXPECT_GT(lost, 65);
  EXPECT_LT(lost, 135);
}

// The board's centre is no skeleton joint: with every effect on and outliers and lost bodies
// certain, it is never lost and never thrown far, yet it has its offsets and jitter.
TEST(TrackerErrorTest, TheBoardsCentreHasNoOutliersAndIsNeverLost) {
  TrackerErrorConfig config;
  config.enabled = true;
  config.outlier_rate_tracked = config.outlier_rate_inferred = 1.0;
  config.body_loss_rate_per_window = 1.0;
  const TrackerErrorModel model(config, 1, 2);
  const std::vector<TruePoint> board = {{JointId::kTarget, {0.0, 4.0, 1.0}}};
  double largest_mm = 0.0, sum_squares_mm2 = 0.0;
  for (std::uint64_t k = 0; k < 300; ++k) {
    const auto errors = Errors(model, k, board);
    ASSERT_EQ(errors.size(), 1u) << k;
    largest_mm = std::max(largest_mm, errors[0].Norm() * 1e3);
    sum_squares_mm2 += errors[0].Norm() * errors[0].Norm() * 1e6;
  }
  // Offsets (sd 6 mm per axis and 6 mm along the ray) and jitter (6 mm at 2 m, so 12 mm
  // across and 18 mm along the ray at 4 m): an RMS of some 25 mm, nothing near 300 mm.
  EXPECT_GT(std::sqrt(sum_squares_mm2 / 300.0), 5.0);
  EXPECT_LT(largest_mm, 150.0);
  // A body under the same config is lost (every window).
  EXPECT_TRUE(Errors(model, 0, Body(2.5)).empty());
}

// The pixel the client reads follows from the erroneous joint (the coordinate mapper); a
// joint pushed out of the image is NotTracked.
TEST(TrackerErrorTest, ThePixelFollowsTheErroneousJoint) {
  TrackerErrorConfig config;
  config.enabled = true;
  const TrackerErrorModel model(config, 5, 6);
  const auto points = Body(3.0, 20.0);
  std::vector<core::TrackedJoint> joints;
  int moved = 0;
  for (std::uint64_t k = 0; k < 100; ++k) {
    Errors(model, k, points, &joints);
    const core::CameraIntrinsics intrinsics;
    for (const core::TrackedJoint& joint : joints) {
      if (joint.state == TrackingState::kNotTracked) continue;
      double u = 0.0, v = 0.0;
      core::ProjectToPixel(intrinsics, joint.p_CJ_m, u, v);  // through the lens
      EXPECT_NEAR(joint.u_px, u, 1e-9);
      EXPECT_NEAR(joint.v_px, v, 1e-9);
      ++moved;
    }
  }
  EXPECT_GT(moved, 500);
  // Every joint an outlier of up to 5 m (3 m in front of the sensor): most leave the image.
  TrackerErrorConfig outlier = Only(&TrackerErrorConfig::outliers);
  outlier.outlier_rate_tracked = 1.0;
  outlier.outlier_radius_mm = 5000.0;
  const TrackerErrorModel far(outlier, 1, 2);
  int not_tracked = 0;
  for (std::uint64_t k = 0; k < 200; ++k) {
    std::vector<core::TrackedJoint> frame;
    Errors(far, k, points, &frame);
    for (const core::TrackedJoint& joint : frame) {
      if (joint.state == TrackingState::kNotTracked) ++not_tracked;
    }
  }
  EXPECT_GT(not_tracked, 100);
}

TEST(TrackerErrorTest, ConfigProblemsNameTheField) {
  TrackerErrorConfig config;
  EXPECT_TRUE(config.Problems().empty());
  config.knee.jitter_mm_at_2m = -1.0;
  config.jitter_rho_per_frame = 1.0;
  config.window_frames = 0;
  const core::ConfigProblems problems = config.Problems();
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_EQ(problems[0].field, "knee.jitter_mm_at_2m");
  EXPECT_EQ(problems[1].field, "jitter_rho_per_frame");
  EXPECT_EQ(problems[2].field, "window_frames");
  EXPECT_THROW(TrackerErrorModel(config, 1, 2), std::invalid_argument);
}

}  // namespace
}  // namespace trigait::sim
