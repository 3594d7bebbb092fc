#pragma once
// The camera model both sides share: a depth camera's intrinsics, where the camera is in the
// world (its placement) and the transforms between the world frame W and the camera frame C.
// The production client measures with it, the simulation renders and tracks with it, so the
// two can never disagree about what a pixel means.
//   W: z up, metres (the rig's world frame; rig/rig_geometry.h).
//   C: x right in the image, y down, z along the optical axis, metres.
#include <string>

#include "core/config_check.h"
#include "core/vec3.h"

namespace trigait::core {

/// Intrinsics of the depth camera, in pixels. Pixel (u, v): u to the right, v down, pixel
/// centres at integer coordinates. Defaults: a Kinect v2 factory calibration
/// (OpenKinect-for-Processing CameraParams; see SENSOR_MODEL.md), FOV 70.0 x 60.2 deg.
/// Lens distortion: the Brown-Conrady model in OpenCV's convention (radial k1, k2, k3,
/// tangential p1, p2; DistortNormalized); defaults: the same factory example, k1 0.0905474,
/// k2 -0.26819, k3 0.0950862, p1 = p2 = 0 (Pinhole() for none).
struct CameraIntrinsics {
  int width_px = 512;
  int height_px = 424;
  double fx_px = 365.456;
  double fy_px = 365.456;
  double cx_px = 254.878;
  double cy_px = 205.395;
  double k1 = 0.0905474;
  double k2 = -0.26819;
  double k3 = 0.0950862;
  double p1 = 0.0;
  double p2 = 0.0;

  /// The default camera without lens distortion.
  static CameraIntrinsics Pinhole() {
    CameraIntrinsics k;
    k.k1 = k.k2 = k.k3 = k.p1 = k.p2 = 0.0;
    return k;
  }
  /// True if any distortion coefficient is not 0.
  bool HasDistortion() const {
    return k1 != 0.0 || k2 != 0.0 || k3 != 0.0 || p1 != 0.0 || p2 != 0.0;
  }
  /// True if the sub-pixel position (u, v) lies on the image: pixel (i, j) covers
  /// [i - 0.5, i + 0.5) x [j - 0.5, j + 0.5). False for NaN.
  bool ContainsPixel(double u_px, double v_px) const {
    return u_px >= -0.5 && u_px < width_px - 0.5 && v_px >= -0.5 && v_px < height_px - 0.5;
  }

  /// What the renderer and the measurement cannot use: an image of 16-4096 pixels a side,
  /// focal lengths of 1-1e5 px, a principal point on the image, radial coefficients within
  /// +/-10 and tangential ones within +/-1, and a radial distortion that can be undone over the
  /// image (r (1 + k1 r^2 + k2 r^4 + k3 r^6) strictly increasing out to 1.5 times the image
  /// corner's radius).
  ConfigProblems Problems() const;
};

/// Brown-Conrady distortion (OpenCV's convention) of normalized image coordinates
/// (x, y) = (X / Z, Y / Z): with r^2 = x^2 + y^2 and a = 1 + k1 r^2 + k2 r^4 + k3 r^6,
///   x_d = x a + 2 p1 x y + p2 (r^2 + 2 x^2),  y_d = y a + p1 (r^2 + 2 y^2) + 2 p2 x y.
void DistortNormalized(const CameraIntrinsics& k, double x, double y, double& x_d, double& y_d);
/// The pixel at which the camera sees the point p_C (z > 0): pinhole, then the lens's
/// distortion: u = fx x_d + cx, v = fy y_d + cy.
void ProjectToPixel(const CameraIntrinsics& k, const Vec3& p_C_m, double& u_px, double& v_px);

/// The inverse of DistortNormalized: the undistorted (x, y) whose distortion is (x_d, y_d), by
/// Newton's method on the model's analytic Jacobian, to 1e-14 (what cv::undistortPoints gives
/// iterated to 1e-12, at a hundredth of its cost for one point: the rig's measurement undoes
/// the lens for every joint of every frame). For intrinsics that pass Problems() (the radial
/// map is monotonic over the image) and points on or near the image; a pinhole returns
/// (x_d, y_d).
void UndistortNormalized(const CameraIntrinsics& k, double x_d, double y_d, double& x, double& y);

/// One sensor's placement and camera.
struct SensorPlacement {
  /// The sensor's name in scenarios and results ("k1").
  std::string name;
  /// Position of the depth camera's optical centre in W, metres.
  Vec3 p_WC_m;
  /// Heading of the optical axis in W, degrees from +x toward +y.
  double yaw_deg = 90.0;
  /// Elevation of the optical axis, degrees (positive up, negative looking down).
  double pitch_deg = 0.0;
  /// Rotation about the optical axis, degrees (positive: the image's right side goes down,
  /// i.e. clockwise as seen from behind the camera).
  double roll_deg = 0.0;
  CameraIntrinsics intrinsics;

  /// A name, a finite position within 1000 m of the origin, yaw in [-360, 720], pitch in
  /// [-89, 89] (a camera looking straight up or down has no heading), roll in [-180, 180], and
  /// the intrinsics' Problems() (fields prefixed "intrinsics.").
  ConfigProblems Problems() const;
};

/// The camera frame C of a sensor in W: x right in the image, y down, z along the optical
/// axis. Returns p_W for a point p_C.
Vec3 CameraToWorld(const SensorPlacement& sensor, const Vec3& p_C_m);
/// Returns p_C for a point p_W (inverse of CameraToWorld).
Vec3 WorldToCamera(const SensorPlacement& sensor, const Vec3& p_W_m);

/// A sensor's camera frame with its rotation made once (CameraRotation's six sines and cosines
/// per point were 4 % of a render-free run): the same results as the two functions above.
class CameraFrame {
 public:
  explicit CameraFrame(const SensorPlacement& sensor);
  Vec3 ToCamera(const Vec3& p_W_m) const;
  Vec3 ToWorld(const Vec3& p_C_m) const;

 private:
  double R_WC_[9];
  Vec3 p_WC_m_;
};
/// The columns of R_WC (camera axes in W), row-major 3x3: R[row * 3 + col].
void CameraRotation(const SensorPlacement& sensor, double R_WC[9]);

}  // namespace trigait::core
