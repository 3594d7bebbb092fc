#pragma once
// Calibration from the walk (docs/fusion.md, "Calibration from the walk"): every sensor's pose
// estimated from what the rig measures anyway, instead of tape distances alone.
// 1. The floor: each sensor's depth frames are back-projected through its lens and the floor
//    found by RANSAC (fusion::FitPlane, normal within floor_max_tilt_deg of the up direction the
//    nominal pose predicts). Its normal in the camera frame C is the world's up u_C; with the
//    camera convention of core::CameraRotation, u_C = (-sin(roll) cos(pitch),
//    -cos(roll) cos(pitch), sin(pitch)), so pitch = asin(u_z), roll = atan2(-u_x, -u_y); the
//    plane's distance from the optical centre is the sensor's height above the floor (z = 0).
//    The median over a sensor's frames is kept.
// 2. The heading and the horizontal position: the tracker's 3D joints (Tracked, with the
//    tracker's depth) of each sensor, levelled with its pitch and roll: q = R(0, pitch, roll) p_C,
//    so that p_W = Rz(yaw) q + (x, y, height). The reference sensor keeps its nominal yaw and
//    (x, y) (the world frame is the tape-measured one of that sensor); every other sensor's
//    (yaw, x, y) is the rigid 2D motion taking its levelled joints onto the reference's world
//    joints at the same instants (the other sensor's track linearly interpolated to the
//    reference's capture times, between two frames at most max_pair_gap_ms apart), found by
//    RANSAC and refitted by Umeyama's method on the inliers (fusion::FitRigid2D).
// The tracker's error common to all views cancels (the same point for every sensor); its
// jitter averages out over the walk; outliers and swaps fall out as RANSAC outliers.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/config_check.h"
#include "core/joint.h"
#include "core/sensor_frame.h"
#include "rig/rig_geometry.h"
#include "rig/wire_format.h"

namespace trigait::rig {

struct CalibrationConfig {
  int reference_sensor = 0;          ///< keeps its nominal yaw and (x, y)
  int floor_stride_px = 4;           ///< every n-th pixel of a frame enters the floor fit
  double floor_inlier_mm = 20.0;     ///< a pixel within this of the plane is floor
  double floor_max_tilt_deg = 20.0;  ///< the floor's normal within this of the nominal up
  double max_pair_gap_ms = 70.0;     ///< interpolate only between frames this close
  double pair_inlier_mm = 80.0;      ///< a pair within this of the motion is an inlier
  int ransac_iterations = 500;
  int min_pairs = 50;  ///< fewer time-aligned pairs with the reference: no estimate
  std::uint64_t seed = 1;

  /// A reference sensor >= 0, a stride of 1-64 px, distances of 1-1000 mm, a tilt of 1-60 deg,
  /// a gap of 1-1000 ms, 10-100000 iterations, 3-1000000 pairs.
  core::ConfigProblems Problems() const;
};

/// The floor as one sensor sees it in one frame.
struct FloorEstimate {
  Eigen::Vector3d up_C = Eigen::Vector3d::Zero();  ///< the world's up in the camera frame
  double height_m = 0.0;                           ///< the optical centre above the floor
  int inliers = 0;
  double rms_mm = 0.0;
  double pitch_deg() const;
  double roll_deg() const;
};

/// The floor in `depth` (pixels back-projected through `intrinsics`, undistorted), the plane
/// nearest the up direction `nominal` predicts. Empty (std::nullopt-like: inliers 0) when no
/// such plane has at least 1000 pixels.
FloorEstimate FloorFromDepth(const core::DepthImage& depth,
                             const core::CameraIntrinsics& intrinsics,
                             const core::SensorPlacement& nominal, const CalibrationConfig& config);

/// What the calibration collects while the rig runs: each sensor's floors and its tracked
/// joints in its camera frame, by capture time.
class CalibrationCollector {
 public:
  explicit CalibrationCollector(int sensor_count);
  /// An accepted measurement: its Tracked joints with a tracker depth become camera-frame
  /// points p_C = z (tan theta1, -tan theta2, 1).
  void AddMeasurement(const MeasurementMessage& message);
  /// A floor seen by `sensor` (ignored when it has no inliers).
  void AddFloor(int sensor, const FloorEstimate& floor);

  struct Sample {
    core::TimeNs time_ns = 0;
    Eigen::Vector3d p_C_m = Eigen::Vector3d::Zero();
  };
  int sensor_count() const { return static_cast<int>(floors_.size()); }
  const std::vector<FloorEstimate>& floors(int sensor) const;
  /// The sensor's samples of a joint, in time order.
  const std::vector<Sample>& samples(int sensor, core::JointId joint) const;

 private:
  std::vector<std::vector<FloorEstimate>> floors_;
  // [sensor][joint index]
  std::vector<std::vector<std::vector<Sample>>> samples_;
};

/// One sensor's estimated pose and what it rests on.
struct SensorCalibration {
  core::SensorPlacement placement;  ///< the nominal one with the estimated pose
  int floor_frames = 0;             ///< frames whose floor entered the median
  double floor_rms_mm = 0.0;        ///< the median frame's plane fit rms
  int pairs = 0;                    ///< time-aligned joint pairs with the reference (0: it)
  int inliers = 0;
  double rms_mm = 0.0;  ///< of the inliers' horizontal residuals
};

/// Estimates every sensor's pose (see the header comment). Throws std::runtime_error naming
/// the sensor when it has no floor, or fewer than min_pairs pairs with the reference, or too
/// few inliers; std::invalid_argument for a configuration with Problems() or a collector of
/// another rig size.
std::vector<SensorCalibration> Calibrate(const CalibrationCollector& collected,
                                         const RigGeometry& nominal,
                                         const CalibrationConfig& config);

}  // namespace trigait::rig
