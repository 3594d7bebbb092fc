#pragma once
// The measurement one client takes of each joint (Yang et al., "Measurement"): the depth D, the
// distance from the joint to the sensor's vertical image plane, as the mean of a patch_px x
// patch_px patch of the depth image centred at the joint's depth pixel (zeros = no return are
// excluded; mm -> m), and the angles from the pinhole model at the joint's sub-pixel (u, v):
//   theta_1 = atan((u - cx) / fx)   (horizontal, positive to the image's right),
//   theta_2 = atan(-(v - cy) / fy)  (vertical, positive up).
// With D = z_C this gives back the camera-frame point (D tan theta_1, -D tan theta_2, D).
#include <vector>

#include "core/joint.h"
#include "core/sensor_frame.h"

namespace trigait::rig {

/// How a client measures. Plain configuration, every field defaulted.
struct MeasurementConfig {
  /// Side of the depth patch, pixels (paper: 20). For an even side the patch spans
  /// [c - side/2, c + side/2 - 1] around the centre pixel c = round(u), round(v).
  int patch_px = 20;
  /// Where D comes from: the depth patch (the paper), or the tracker's camera-space z of the
  /// joint (the ideal mode: no background pixels, no surface-versus-centre offset).
  enum class DepthSource { kDepthPatch, kTrackerJoint };
  DepthSource depth_source = DepthSource::kDepthPatch;

  /// A patch of 1-512 pixels a side.
  core::ConfigProblems Problems() const;
};

/// What a client reports of one joint.
struct JointMeasurement {
  core::JointId joint = core::JointId::kHipLeft;
  /// The tracker's state, forced to kNotTracked when no valid depth or angle could be taken
  /// (all-zero or empty patch, (u, v) off the image or non-finite, tracker z <= 0).
  core::TrackingState state = core::TrackingState::kNotTracked;
  /// D in metres; 0 when the state is kNotTracked.
  double depth_m = 0.0;
  double theta1_rad = 0.0;
  double theta2_rad = 0.0;
  /// Non-zero pixels that entered the patch mean (0 in kTrackerJoint mode or when invalid).
  int patch_valid_px = 0;
  /// The tracker's camera-space z of the joint (the SDK's CameraSpacePoint.Z), metres, whatever
  /// D is: with the angles it gives the tracker's own 3D joint (multi-view fusion); 0 when the
  /// state is kNotTracked or the tracker has no positive z.
  double tracker_depth_m = 0.0;
};

/// Measures every joint of `frame` (in the frame's joint order; a kNotTracked joint is passed
/// through as kNotTracked). Never produces NaN. Throws std::invalid_argument if the
/// configuration or the intrinsics have Problems().
std::vector<JointMeasurement> MeasureJoints(const core::SensorFrame& frame,
                                            const core::CameraIntrinsics& k,
                                            const MeasurementConfig& config);

/// The mean of the non-zero pixels of the patch_px x patch_px patch centred at pixel
/// (u_px, v_px), clipped to the image, millimetres; `valid_px` receives the count. Returns 0
/// with valid_px = 0 when no pixel is valid (or the image's size does not match its data).
double PatchMeanDepthMm(const core::DepthImage& depth, int u_px, int v_px, int patch_px,
                        int& valid_px);

}  // namespace trigait::rig
