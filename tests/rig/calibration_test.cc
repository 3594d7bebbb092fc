#include "rig/calibration.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/random.h"

namespace trigait::rig {
namespace {

core::SensorPlacement Placement(const std::string& name, Eigen::Vector3d p, double yaw_deg,
                                double pitch_deg, double roll_deg) {
  core::SensorPlacement sensor;
  sensor.name = name;
  sensor.p_WC_m = {p.x(), p.y(), p.z()};
  sensor.yaw_deg = yaw_deg;
  sensor.pitch_deg = pitch_deg;
  sensor.roll_deg = roll_deg;
  return sensor;
}

// The depth image (uint16 mm, z_C) of the floor z = 0 seen from `sensor`: each pixel's ray
// through the lens (cv::undistortPoints) to the floor; pixels above the horizon or beyond
// 8 m have no return. Pixels in the box [u0, u1) x [v0, v1) see a body at 1.5 m instead.
core::DepthImage FloorImage(const core::SensorPlacement& sensor, int u0 = 0, int u1 = 0, int v0 = 0,
                            int v1 = 0) {
  const core::CameraIntrinsics& k = sensor.intrinsics;
  core::DepthImage image;
  image.width_px = k.width_px;
  image.height_px = k.height_px;
  image.depth_mm.assign(static_cast<std::size_t>(k.width_px * k.height_px), 0);
  std::vector<cv::Point2d> pixels;
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) pixels.emplace_back(u, v);
  }
  std::vector<cv::Point2d> normalized;
  const cv::Matx33d camera(k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
  const cv::Matx<double, 1, 5> distortion(k.k1, k.k2, k.p1, k.p2, k.k3);
  cv::undistortPoints(pixels, normalized, camera, distortion, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-12));
  const Eigen::Matrix3d R_WC = CameraRotationMatrix(sensor);
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const int u = static_cast<int>(pixels[i].x);
    const int v = static_cast<int>(pixels[i].y);
    double z_m = 0.0;
    if (u >= u0 && u < u1 && v >= v0 && v < v1) {
      z_m = 1.5;
    } else {
      const Eigen::Vector3d ray_W = R_WC * Eigen::Vector3d(normalized[i].x, normalized[i].y, 1.0);
      if (ray_W.z() < 0.0) z_m = sensor.p_WC_m.z / -ray_W.z();  // p_C = z (x, y, 1)
      if (z_m > 8.0) z_m = 0.0;
    }
    image.depth_mm[i] = static_cast<std::uint16_t>(std::lround(z_m * 1000.0));
  }
  return image;
}

// The floor gives pitch, roll and height: with the factory lens and a body covering a sixth of
// the image, within 0.02 deg and 1 mm (the mm rounding of the depth is the only noise).
TEST(CalibrationTest, FloorGivesPitchRollAndHeight) {
  CalibrationConfig config;
  for (const auto& [pitch, roll, height] : std::vector<std::tuple<double, double, double>>{
           {-28.0, 0.0, 2.2}, {-20.0, 3.0, 1.6}, {-35.0, -2.5, 2.8}}) {
    const core::SensorPlacement sensor = Placement("k", {1.0, 2.0, height}, 75.0, pitch, roll);
    // The nominal pose the fit starts from is 5 deg off.
    const core::SensorPlacement nominal =
        Placement("k", {1.0, 2.0, height}, 75.0, pitch + 5.0, roll - 3.0);
    const FloorEstimate floor =
        FloorFromDepth(FloorImage(sensor, 200, 300, 200, 350), sensor.intrinsics, nominal, config);
    ASSERT_GT(floor.inliers, 2000) << pitch;
    EXPECT_NEAR(floor.pitch_deg(), pitch, 0.02);
    EXPECT_NEAR(floor.roll_deg(), roll, 0.02);
    EXPECT_NEAR(floor.height_m, height, 0.001);
    EXPECT_LT(floor.rms_mm, 1.0);
  }
}

// No floor: a camera looking up sees nothing below its horizon; an empty or mismatched image.
TEST(CalibrationTest, NoFloorIsNoEstimate) {
  CalibrationConfig config;
  const core::SensorPlacement up = Placement("k", {0, 0, 2.0}, 0.0, 40.0, 0.0);
  EXPECT_EQ(FloorFromDepth(FloorImage(up), up.intrinsics, up, config).inliers, 0);
  core::DepthImage empty;
  EXPECT_EQ(FloorFromDepth(empty, up.intrinsics, up, config).inliers, 0);
  core::DepthImage mismatched;
  mismatched.width_px = 10;
  mismatched.height_px = 10;
  mismatched.depth_mm.assign(5, 1000);
  EXPECT_EQ(FloorFromDepth(mismatched, up.intrinsics, up, config).inliers, 0);
}

// The rig of these tests: k1 at the origin, k2 and k3 around a walking area at (2, 2), tilted
// and rolled; the truth the calibration must find.
std::vector<core::SensorPlacement> TrueRig() {
  return {Placement("k1", {0.0, 0.0, 2.2}, 45.0, -28.0, 0.0),
          Placement("k2", {4.1, 0.2, 2.15}, 133.0, -26.0, 1.5),
          Placement("k3", {2.0, 4.6, 2.3}, 268.0, -30.0, -2.0),
          Placement("k4", {-0.5, 3.5, 2.0}, -35.0, -22.0, 0.5)};
}

// Feeds `collector` noise-free joints of the six joints, each moving at its own constant
// velocity over `duration_s` (so linear interpolation is exact), seen by every sensor at 60 ms
// intervals with its own phase, plus each sensor's exact floor.
void FeedWalk(const std::vector<core::SensorPlacement>& rig, CalibrationCollector& collector,
              double duration_s = 10.0) {
  core::Rng rng(17);
  std::vector<Eigen::Vector3d> start, velocity;
  for (int j = 0; j < 6; ++j) {
    start.emplace_back(rng.Uniform(0.8, 1.6), rng.Uniform(1.5, 2.5), rng.Uniform(0.1, 1.0));
    velocity.emplace_back(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), rng.Uniform(-0.02, 0.02));
  }
  for (std::size_t s = 0; s < rig.size(); ++s) {
    const Eigen::Matrix3d R_WC = CameraRotationMatrix(rig[s]);
    const Eigen::Vector3d p_WC(rig[s].p_WC_m.x, rig[s].p_WC_m.y, rig[s].p_WC_m.z);
    const core::TimeNs phase_ns = static_cast<core::TimeNs>(s) * 13'000'000;
    for (core::TimeNs t = phase_ns; t < core::SecondsToNs(duration_s); t += 60'000'000) {
      MeasurementMessage m;
      m.sensor_index = static_cast<std::uint16_t>(s);
      m.capture_time_ns = t;
      for (int j = 0; j < 6; ++j) {
        const Eigen::Vector3d p_W = start[static_cast<std::size_t>(j)] +
                                    core::NsToSeconds(t) * velocity[static_cast<std::size_t>(j)];
        const Eigen::Vector3d p_C = R_WC.transpose() * (p_W - p_WC);
        WireJoint w;
        w.joint = static_cast<core::JointId>(j);
        w.state = core::TrackingState::kTracked;
        w.depth_m = p_C.z();
        w.tracker_depth_m = p_C.z();
        w.theta1_rad = std::atan(p_C.x() / p_C.z());
        w.theta2_rad = std::atan(-p_C.y() / p_C.z());
        m.joints.push_back(w);
      }
      collector.AddMeasurement(m);
    }
    FloorEstimate floor;
    floor.up_C = R_WC.row(2).transpose();
    floor.height_m = rig[s].p_WC_m.z;
    floor.inliers = 5000;
    collector.AddFloor(static_cast<int>(s), floor);
  }
}

// Exact on noise-free data: told poses 0.2 m and 5 deg off (the reference's right), every
// sensor's pose is recovered to 1e-6 m and 1e-5 deg, with 3 and with 4 sensors, and with k2 as
// the reference.
TEST(CalibrationTest, ExactOnNoiseFreeJoints) {
  for (const int sensor_count : {3, 4}) {
    for (const int reference : {0, 1}) {
      std::vector<core::SensorPlacement> truth = TrueRig();
      truth.resize(static_cast<std::size_t>(sensor_count));
      RigGeometry told;
      told.sensors = truth;
      told.plane_tolerance_m = 1.0;
      for (int s = 0; s < sensor_count; ++s) {
        if (s == reference) continue;
        core::SensorPlacement& wrong = told.sensors[static_cast<std::size_t>(s)];
        wrong.p_WC_m = wrong.p_WC_m + core::Vec3{0.2, -0.1, 0.05};
        wrong.yaw_deg += 5.0;
        wrong.pitch_deg -= 3.0;
        wrong.roll_deg += 2.0;
      }
      CalibrationCollector collector(sensor_count);
      FeedWalk(truth, collector);
      CalibrationConfig config;
      config.reference_sensor = reference;
      const std::vector<SensorCalibration> result = Calibrate(collector, told, config);
      ASSERT_EQ(result.size(), static_cast<std::size_t>(sensor_count));
      for (int s = 0; s < sensor_count; ++s) {
        const core::SensorPlacement& got = result[static_cast<std::size_t>(s)].placement;
        const core::SensorPlacement& want = truth[static_cast<std::size_t>(s)];
        EXPECT_EQ(got.name, want.name);
        EXPECT_LT((got.p_WC_m - want.p_WC_m).Norm(), 1e-6) << want.name << " ref " << reference;
        EXPECT_NEAR(got.yaw_deg, want.yaw_deg, 1e-5) << want.name;
        EXPECT_NEAR(got.pitch_deg, want.pitch_deg, 1e-5) << want.name;
        EXPECT_NEAR(got.roll_deg, want.roll_deg, 1e-5) << want.name;
        if (s != reference) {
          EXPECT_GE(result[static_cast<std::size_t>(s)].pairs, 900);
          EXPECT_LT(result[static_cast<std::size_t>(s)].rms_mm, 1e-3);
        } else {
          EXPECT_EQ(result[static_cast<std::size_t>(s)].pairs, 0);
        }
      }
    }
  }
}

// What the calibration cannot do is an error naming the sensor.
TEST(CalibrationTest, MissingDataNamesTheSensor) {
  const std::vector<core::SensorPlacement> truth = {TrueRig()[0], TrueRig()[1], TrueRig()[2]};
  RigGeometry told;
  told.sensors = truth;
  told.plane_tolerance_m = 1.0;
  const auto message = [&](const CalibrationCollector& collector, CalibrationConfig config) {
    try {
      static_cast<void>(Calibrate(collector, told, config));
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // k3 never saw the floor.
  CalibrationCollector no_floor(3);
  FeedWalk(truth, no_floor);
  CalibrationCollector without_k3_floor(3);
  {
    CalibrationCollector full(3);
    FeedWalk(truth, full);
    for (int s = 0; s < 2; ++s) without_k3_floor.AddFloor(s, full.floors(s).front());
  }
  EXPECT_NE(message(without_k3_floor, {}).find("sensor 'k3' saw no floor"), std::string::npos);
  // k2's joints are never seen at the same time as k1's (its walk is 100 s later).
  CalibrationCollector apart(3);
  FeedWalk(truth, apart);
  CalibrationCollector late(3);
  for (int s = 0; s < 3; ++s) late.AddFloor(s, apart.floors(s).front());
  for (int s : {0, 2}) {
    MeasurementMessage m;
    m.sensor_index = static_cast<std::uint16_t>(s);
    for (const CalibrationCollector::Sample& sample : apart.samples(s, core::JointId::kHipLeft)) {
      m.capture_time_ns = sample.time_ns;
      WireJoint w;
      w.state = core::TrackingState::kTracked;
      w.tracker_depth_m = sample.p_C_m.z();
      w.theta1_rad = std::atan(sample.p_C_m.x() / sample.p_C_m.z());
      w.theta2_rad = std::atan(-sample.p_C_m.y() / sample.p_C_m.z());
      m.joints = {w};
      late.AddMeasurement(m);
    }
  }
  for (const CalibrationCollector::Sample& sample : apart.samples(1, core::JointId::kHipLeft)) {
    MeasurementMessage m;
    m.sensor_index = 1;
    m.capture_time_ns = sample.time_ns + core::SecondsToNs(100.0);
    WireJoint w;
    w.state = core::TrackingState::kTracked;
    w.tracker_depth_m = sample.p_C_m.z();
    m.joints = {w};
    late.AddMeasurement(m);
  }
  EXPECT_NE(message(late, {}).find("sensor 'k2' has 0 joints seen at the same time as 'k1'"),
            std::string::npos)
      << message(late, {});
  // A collector of another rig, a reference out of the rig, a bad configuration.
  EXPECT_NE(message(CalibrationCollector(2), {}).find("the collector has 2 sensors"),
            std::string::npos);
  CalibrationConfig far;
  far.reference_sensor = 3;
  EXPECT_NE(message(no_floor, far).find("reference sensor 3"), std::string::npos);
  CalibrationConfig bad;
  bad.floor_stride_px = 0;
  EXPECT_NE(message(no_floor, bad).find("floor_stride_px"), std::string::npos);
}

// Only Tracked joints with a tracker depth and finite angles are collected, in time order
// whatever order the datagrams came in.
TEST(CalibrationTest, CollectsTrackedJointsInTimeOrder) {
  CalibrationCollector collector(2);
  const auto message = [](core::TimeNs t, core::TrackingState state, double depth_m) {
    MeasurementMessage m;
    m.sensor_index = 1;
    m.capture_time_ns = t;
    WireJoint w;
    w.joint = core::JointId::kKneeLeft;
    w.state = state;
    w.tracker_depth_m = depth_m;
    w.theta1_rad = 0.1;
    w.theta2_rad = -0.2;
    m.joints = {w};
    return m;
  };
  collector.AddMeasurement(message(300, core::TrackingState::kTracked, 3.0));
  collector.AddMeasurement(message(100, core::TrackingState::kTracked, 2.0));
  collector.AddMeasurement(message(200, core::TrackingState::kInferred, 2.5));
  collector.AddMeasurement(message(250, core::TrackingState::kTracked, 0.0));
  MeasurementMessage other = message(150, core::TrackingState::kTracked, 2.0);
  other.sensor_index = 7;  // not of this rig
  collector.AddMeasurement(other);
  const auto& samples = collector.samples(1, core::JointId::kKneeLeft);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[0].time_ns, 100);
  EXPECT_EQ(samples[1].time_ns, 300);
  EXPECT_NEAR(samples[0].p_C_m.x(), 2.0 * std::tan(0.1), 1e-12);
  EXPECT_NEAR(samples[0].p_C_m.y(), -2.0 * std::tan(-0.2), 1e-12);
  EXPECT_DOUBLE_EQ(samples[0].p_C_m.z(), 2.0);
  EXPECT_TRUE(collector.samples(0, core::JointId::kKneeLeft).empty());
  // A floor without inliers is no floor.
  collector.AddFloor(0, FloorEstimate{});
  EXPECT_TRUE(collector.floors(0).empty());
}

}  // namespace
}  // namespace trigait::rig
