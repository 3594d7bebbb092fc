#include "rig/measurement.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

namespace trigait::rig {
namespace {

// The undistorted normalized coordinates of pixel (u, v) (cv::undistortPoints with the
// Brown-Conrady coefficients in OpenCV's order k1, k2, p1, p2, k3).
void UndistortPixel(const core::CameraIntrinsics& k, double u_px, double v_px, double& x,
                    double& y) {
  const cv::Matx33d camera(k.fx_px, 0.0, k.cx_px, 0.0, k.fy_px, k.cy_px, 0.0, 0.0, 1.0);
  const cv::Matx<double, 1, 5> distortion(k.k1, k.k2, k.p1, k.p2, k.k3);
  const std::vector<cv::Point2d> distorted{{u_px, v_px}};
  std::vector<cv::Point2d> undistorted;
  cv::undistortPoints(
      distorted, undistorted, camera, distortion, cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  x = undistorted[0].x;
  y = undistorted[0].y;
}

}  // namespace

double PatchMeanDepthMm(const core::DepthImage& depth, int u_px, int v_px, int patch_px,
                        int& valid_px) {
  valid_px = 0;
  // An image whose data does not match its size is treated as having no depth.
  if (depth.width_px <= 0 || depth.height_px <= 0 ||
      depth.depth_mm.size() !=
          static_cast<std::size_t>(depth.width_px) * static_cast<std::size_t>(depth.height_px)) {
    return 0.0;
  }
  // The patch [c - side/2, c - side/2 + side - 1], clipped to the image.
  const int half = patch_px / 2;
  const int u0 = std::max(0, u_px - half);
  const int v0 = std::max(0, v_px - half);
  const int u1 = std::min(depth.width_px - 1, u_px - half + patch_px - 1);
  const int v1 = std::min(depth.height_px - 1, v_px - half + patch_px - 1);
  // Sum the non-zero pixels.
  std::uint64_t sum_mm = 0;
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const std::uint16_t d = depth.At(u, v);
      if (d != 0) {
        sum_mm += d;
        ++valid_px;
      }
    }
  }
  return valid_px == 0 ? 0.0 : static_cast<double>(sum_mm) / valid_px;
}

core::ConfigProblems MeasurementConfig::Problems() const {
  core::ConfigCheck check;
  check.IntRange("patch_px", patch_px, 1, 512);
  return check.problems();
}

std::vector<JointMeasurement> MeasureJoints(const core::SensorFrame& frame,
                                            const core::CameraIntrinsics& k,
                                            const MeasurementConfig& config) {
  // Validate the configuration and the intrinsics.
  core::ThrowIfInvalid("measurement", config.Problems());
  core::ThrowIfInvalid("measurement: intrinsics", k.Problems());

  std::vector<JointMeasurement> result;
  result.reserve(frame.joints.size());
  for (const core::TrackedJoint& joint : frame.joints) {
    JointMeasurement m;
    m.joint = joint.joint;
    m.state = joint.state;
    // The angles need a finite pixel position on (or within half a pixel of) the image.
    const bool pixel_ok = std::isfinite(joint.u_px) && std::isfinite(joint.v_px) &&
                          joint.u_px > -0.5 && joint.v_px > -0.5 &&
                          joint.u_px < frame.depth.width_px - 0.5 &&
                          joint.v_px < frame.depth.height_px - 0.5;
    if (m.state == core::TrackingState::kNotTracked || !pixel_ok) {
      m.state = core::TrackingState::kNotTracked;
      result.push_back(m);
      continue;
    }
    // D: the depth patch's mean, or the tracker's z.
    double depth_m = 0.0;
    if (config.depth_source == MeasurementConfig::DepthSource::kDepthPatch) {
      const int u = static_cast<int>(std::lround(joint.u_px));
      const int v = static_cast<int>(std::lround(joint.v_px));
      depth_m = PatchMeanDepthMm(frame.depth, u, v, config.patch_px, m.patch_valid_px) * 1e-3;
    } else {
      depth_m = joint.p_CJ_m.z;
    }
    if (!std::isfinite(depth_m) || depth_m <= 0.0) {
      m.state = core::TrackingState::kNotTracked;
      m.patch_valid_px = 0;
      result.push_back(m);
      continue;
    }
    m.depth_m = depth_m;
    // The tracker's own depth of the joint, whatever D is (0 when it has none).
    m.tracker_depth_m =
        std::isfinite(joint.p_CJ_m.z) && joint.p_CJ_m.z > 0.0 ? joint.p_CJ_m.z : 0.0;
    // theta_1 = atan(x), theta_2 = atan(-y) for the pixel's undistorted normalized
    // coordinates (x, y): (u - cx) / fx and (v - cy) / fy for a pinhole camera, else
    // OpenCV's undistortPoints, iterated to 1e-12 (its default stops after 5 iterations).
    double x = (joint.u_px - k.cx_px) / k.fx_px;
    double y = (joint.v_px - k.cy_px) / k.fy_px;
    if (k.HasDistortion()) UndistortPixel(k, joint.u_px, joint.v_px, x, y);
    m.theta1_rad = std::atan(x);
    m.theta2_rad = std::atan(-y);
    result.push_back(m);
  }
  return result;
}

}  // namespace trigait::rig
