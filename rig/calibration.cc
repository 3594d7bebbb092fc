#include "rig/calibration.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <stdexcept>

#include "fusion/rigid_fit.h"

namespace trigait::rig {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
// A floor needs this many pixels to count (a 512 x 424 image at stride 4 has 13568).
constexpr int kMinFloorInliers = 1000;

// The median of `values` (not empty).
double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// The noise group of a joint: its kind (the tracker's errors differ by kind of joint).
int JointKindOf(core::JointId joint) {
  switch (joint) {
    case core::JointId::kHipLeft:
    case core::JointId::kHipRight:
      return 0;
    case core::JointId::kKneeLeft:
    case core::JointId::kKneeRight:
      return 1;
    case core::JointId::kAnkleLeft:
    case core::JointId::kAnkleRight:
      return 2;
    default:
      return 3;
  }
}

// `angle_deg` moved by whole turns to within 180 deg of `near_deg`.
double NearestTurn(double angle_deg, double near_deg) {
  return angle_deg - 360.0 * std::round((angle_deg - near_deg) / 360.0);
}

}  // namespace

core::ConfigProblems CalibrationConfig::Problems() const {
  core::ConfigCheck check;
  check.IntRange("reference_sensor", reference_sensor, 0, 1000)
      .IntRange("floor_stride_px", floor_stride_px, 1, 64)
      .Range("floor_inlier_mm", floor_inlier_mm, 1.0, 1000.0)
      .Range("floor_max_tilt_deg", floor_max_tilt_deg, 1.0, 60.0)
      .Range("max_pair_gap_ms", max_pair_gap_ms, 1.0, 1000.0)
      .Range("pair_inlier_mm", pair_inlier_mm, 1.0, 1000.0)
      .IntRange("ransac_iterations", ransac_iterations, 10, 100000)
      .IntRange("min_pairs", min_pairs, 3, 1000000);
  return check.problems();
}

double FloorEstimate::pitch_deg() const {
  return std::asin(std::clamp(up_C.z(), -1.0, 1.0)) * kDegPerRad;
}

double FloorEstimate::roll_deg() const { return std::atan2(-up_C.x(), -up_C.y()) * kDegPerRad; }

FloorEstimate FloorFromDepth(const core::DepthImage& depth, const core::CameraIntrinsics& k,
                             const core::SensorPlacement& nominal,
                             const CalibrationConfig& config) {
  FloorEstimate floor;
  if (depth.width_px <= 0 || depth.height_px <= 0 ||
      depth.depth_mm.size() !=
          static_cast<std::size_t>(depth.width_px) * static_cast<std::size_t>(depth.height_px)) {
    return floor;
  }
  // The pixels with a return, every stride-th, and their undistorted normalized coordinates
  // (OpenCV's Brown-Conrady model, k1, k2, p1, p2, k3).
  std::vector<cv::Point2d> pixels;
  std::vector<double> depths_m;
  for (int v = 0; v < depth.height_px; v += config.floor_stride_px) {
    for (int u = 0; u < depth.width_px; u += config.floor_stride_px) {
      const std::uint16_t d = depth.At(u, v);
      if (d == 0) continue;
      pixels.emplace_back(u, v);
      depths_m.push_back(d * 1e-3);
    }
  }
  if (pixels.size() < static_cast<std::size_t>(kMinFloorInliers)) return floor;
  std::vector<cv::Point2d> normalized;
  const cv::Matx33d camera(k.fx_px, 0.0, k.cx_px, 0.0, k.fy_px, k.cy_px, 0.0, 0.0, 1.0);
  const cv::Matx<double, 1, 5> distortion(k.k1, k.k2, k.p1, k.p2, k.k3);
  cv::undistortPoints(pixels, normalized, camera, distortion, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-10));
  // Back-projection: the depth is z_C, so p_C = z (x, y, 1).
  std::vector<Eigen::Vector3d> points;
  points.reserve(pixels.size());
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    points.emplace_back(depths_m[i] * normalized[i].x, depths_m[i] * normalized[i].y, depths_m[i]);
  }
  // The world's up in the nominal camera frame: the third row of R_WC.
  const Eigen::Vector3d nominal_up_C = CameraRotationMatrix(nominal).row(2).transpose();
  fusion::RansacConfig ransac;
  ransac.inlier_distance_m = config.floor_inlier_mm * 1e-3;
  ransac.iterations = config.ransac_iterations;
  ransac.seed = config.seed;
  const auto plane =
      fusion::FitPlane(points, nominal_up_C, config.floor_max_tilt_deg / kDegPerRad, ransac);
  if (!plane || plane.value().inliers < kMinFloorInliers) return floor;
  // n . p + d = 0 with n toward the nominal up: the camera (p = 0) is d above the plane.
  floor.up_C = plane.value().normal;
  floor.height_m = plane.value().offset_m;
  floor.inliers = plane.value().inliers;
  floor.rms_mm = plane.value().rms_m * 1e3;
  if (!(floor.height_m > 0.0)) floor = FloorEstimate{};  // the camera below its floor: none
  return floor;
}

CalibrationCollector::CalibrationCollector(int sensor_count)
    : floors_(static_cast<std::size_t>(std::max(sensor_count, 0))),
      samples_(static_cast<std::size_t>(std::max(sensor_count, 0)),
               std::vector<std::vector<Sample>>(static_cast<std::size_t>(core::kJointCount))) {}

void CalibrationCollector::AddMeasurement(const MeasurementMessage& message) {
  if (message.sensor_index >= samples_.size()) return;
  for (const WireJoint& w : message.joints) {
    if (w.state != core::TrackingState::kTracked || !(w.tracker_depth_m > 0.0)) continue;
    const auto joint = static_cast<std::size_t>(w.joint);
    if (joint >= static_cast<std::size_t>(core::kJointCount)) continue;
    const double z = w.tracker_depth_m;
    const Eigen::Vector3d p_C(z * std::tan(w.theta1_rad), -z * std::tan(w.theta2_rad), z);
    if (!p_C.allFinite()) continue;
    std::vector<Sample>& series = samples_[message.sensor_index][joint];
    // Kept in time order (datagrams may arrive out of order).
    const Sample sample{message.capture_time_ns, p_C};
    const auto at = std::upper_bound(series.begin(), series.end(), sample.time_ns,
                                     [](core::TimeNs t, const Sample& s) { return t < s.time_ns; });
    series.insert(at, sample);
  }
}

void CalibrationCollector::AddFloor(int sensor, const FloorEstimate& floor) {
  if (sensor < 0 || sensor >= sensor_count() || floor.inliers <= 0) return;
  floors_[static_cast<std::size_t>(sensor)].push_back(floor);
}

const std::vector<FloorEstimate>& CalibrationCollector::floors(int sensor) const {
  return floors_.at(static_cast<std::size_t>(sensor));
}

const std::vector<CalibrationCollector::Sample>& CalibrationCollector::samples(
    int sensor, core::JointId joint) const {
  return samples_.at(static_cast<std::size_t>(sensor)).at(static_cast<std::size_t>(joint));
}

std::vector<SensorCalibration> Calibrate(const CalibrationCollector& collected,
                                         const RigGeometry& nominal,
                                         const CalibrationConfig& config) {
  core::ThrowIfInvalid("calibration", config.Problems());
  const int sensor_count = static_cast<int>(nominal.sensors.size());
  if (collected.sensor_count() != sensor_count) {
    throw std::invalid_argument("calibration: the collector has " +
                                std::to_string(collected.sensor_count()) + " sensors, the rig " +
                                std::to_string(sensor_count));
  }
  if (config.reference_sensor >= sensor_count) {
    throw std::invalid_argument("calibration: reference sensor " +
                                std::to_string(config.reference_sensor) + " of a rig of " +
                                std::to_string(sensor_count));
  }

  // 1. Every sensor's pitch, roll and height from its floors (medians over the frames).
  std::vector<SensorCalibration> result(static_cast<std::size_t>(sensor_count));
  for (int s = 0; s < sensor_count; ++s) {
    const core::SensorPlacement& given = nominal.sensors[static_cast<std::size_t>(s)];
    const std::vector<FloorEstimate>& floors = collected.floors(s);
    if (floors.empty()) {
      throw std::runtime_error("calibration: sensor '" + given.name +
                               "' saw no floor (no plane of " + std::to_string(kMinFloorInliers) +
                               " pixels within " + std::to_string(config.floor_max_tilt_deg) +
                               " deg of the up direction its nominal pose predicts)");
    }
    std::vector<double> pitches, rolls, heights, rms;
    for (const FloorEstimate& floor : floors) {
      pitches.push_back(floor.pitch_deg());
      rolls.push_back(NearestTurn(floor.roll_deg(), given.roll_deg));
      heights.push_back(floor.height_m);
      rms.push_back(floor.rms_mm);
    }
    SensorCalibration& out = result[static_cast<std::size_t>(s)];
    out.placement = given;
    out.placement.pitch_deg = Median(pitches);
    out.placement.roll_deg = Median(rolls);
    out.placement.p_WC_m.z = Median(heights);  // the floor is the world's z = 0
    out.floor_frames = static_cast<int>(floors.size());
    out.floor_rms_mm = Median(rms);
  }

  // 2. The heading and (x, y) of every sensor but the reference, which keeps its given ones:
  // first each against the reference alone, then (passes 2 and on) each against the mean of
  // every other sensor's world joints at its own capture times, with the others' current
  // estimates (Gauss-Seidel: an update is used at once). Each pass fits the rigid 2D motion of
  // the sensor's levelled joints onto those targets.
  const auto reference = static_cast<std::size_t>(config.reference_sensor);
  const core::TimeNs max_gap_ns = core::MsToNs(config.max_pair_gap_ms);
  // A sensor's camera-frame joint at time t, linearly interpolated between its two frames
  // around t when they are at most max_gap apart.
  const auto interpolate = [&](int sensor, core::JointId joint, core::TimeNs t,
                               Eigen::Vector3d& p_C) {
    const auto& series = collected.samples(sensor, joint);
    const auto after = std::lower_bound(
        series.begin(), series.end(), t,
        [](const CalibrationCollector::Sample& m, core::TimeNs time) { return m.time_ns < time; });
    if (after == series.end()) return false;
    if (after->time_ns == t) {
      p_C = after->p_C_m;
      return true;
    }
    if (after == series.begin()) return false;
    const auto before = std::prev(after);
    const core::TimeNs gap_ns = after->time_ns - before->time_ns;
    if (gap_ns <= 0 || gap_ns > max_gap_ns) return false;
    const double share = static_cast<double>(t - before->time_ns) / static_cast<double>(gap_ns);
    p_C = before->p_C_m + share * (after->p_C_m - before->p_C_m);
    return true;
  };
  const auto world_pose = [&](int sensor, Eigen::Matrix3d& R_WC, Eigen::Vector3d& p_WC) {
    const core::SensorPlacement& p = result[static_cast<std::size_t>(sensor)].placement;
    R_WC = CameraRotationMatrix(p);
    p_WC = Eigen::Vector3d(p.p_WC_m.x, p.p_WC_m.y, p.p_WC_m.z);
  };
  constexpr int kPasses = 4;
  for (int pass = 0; pass < kPasses; ++pass) {
    for (int s = 0; s < sensor_count; ++s) {
      if (static_cast<std::size_t>(s) == reference) continue;
      SensorCalibration& out = result[static_cast<std::size_t>(s)];
      // The sensors whose joints are the targets: the reference first, then everyone else.
      std::vector<int> others;
      for (int o = 0; o < sensor_count; ++o) {
        if (o != s && (pass > 0 || static_cast<std::size_t>(o) == reference)) others.push_back(o);
      }
      std::vector<Eigen::Matrix3d> R_others(others.size());
      std::vector<Eigen::Vector3d> p_others(others.size());
      for (std::size_t k = 0; k < others.size(); ++k)
        world_pose(others[k], R_others[k], p_others[k]);
      core::SensorPlacement level = out.placement;
      level.yaw_deg = 0.0;
      const Eigen::Matrix3d R_level = CameraRotationMatrix(level);  // q = R(0, pitch, roll) p_C
      std::vector<Eigen::Vector2d> from, to;
      std::vector<int> kinds;  // the noise groups: hips, knees, ankles, other points
      for (int j = 0; j < core::kJointCount; ++j) {
        const auto joint = static_cast<core::JointId>(j);
        const int kind = JointKindOf(joint);
        for (const CalibrationCollector::Sample& mine : collected.samples(s, joint)) {
          Eigen::Vector3d target = Eigen::Vector3d::Zero();
          int seen = 0;
          for (std::size_t k = 0; k < others.size(); ++k) {
            Eigen::Vector3d p_C;
            if (!interpolate(others[k], joint, mine.time_ns, p_C)) continue;
            target += R_others[k] * p_C + p_others[k];
            ++seen;
          }
          if (seen == 0) continue;
          target /= seen;
          const Eigen::Vector3d q = R_level * mine.p_C_m;
          from.emplace_back(q.x(), q.y());
          to.emplace_back(target.x(), target.y());
          kinds.push_back(kind);
        }
      }
      out.pairs = static_cast<int>(from.size());
      const std::string& ref_name = result[reference].placement.name;
      if (out.pairs < config.min_pairs) {
        throw std::runtime_error("calibration: sensor '" + out.placement.name + "' has " +
                                 std::to_string(out.pairs) + " joints seen at the same time as '" +
                                 ref_name + "' (it needs " + std::to_string(config.min_pairs) +
                                 "): the two must see the walk together");
      }
      fusion::RansacConfig ransac;
      ransac.inlier_distance_m = config.pair_inlier_mm * 1e-3;
      ransac.iterations = config.ransac_iterations;
      ransac.seed = config.seed + static_cast<std::uint64_t>(s);
      const auto motion = fusion::FitRigid2D(from, to, kinds, ransac);
      if (!motion || motion.value().inliers < config.min_pairs / 2) {
        throw std::runtime_error("calibration: sensor '" + out.placement.name +
                                 "': its joints and '" + ref_name +
                                 "''s agree under no single motion (too few inliers)");
      }
      out.inliers = motion.value().inliers;
      out.rms_mm = motion.value().rms_m * 1e3;
      out.placement.yaw_deg = NearestTurn(motion.value().angle_rad * kDegPerRad,
                                          nominal.sensors[static_cast<std::size_t>(s)].yaw_deg);
      out.placement.p_WC_m.x = motion.value().shift_m.x();
      out.placement.p_WC_m.y = motion.value().shift_m.y();
    }
  }
  return result;
}

}  // namespace trigait::rig
