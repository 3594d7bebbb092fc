#pragma once
// The depth camera's lens in the simulated image. OSMesa renders a pinhole image; a real Kinect's
// image is distorted (Brown-Conrady, core/camera.h). Each pixel of the distorted image looks
// along the ray of its undistorted normalized coordinates (x, y) (the lens model's inverse,
// core::UndistortNormalized, once per sensor); the pinhole image is rendered with a focal length just short enough that
// every such ray falls inside it, and each distorted pixel takes the depth of the nearest
// pinhole pixel on its ray (cv::remap, nearest neighbour: depths are never blended across an
// edge). The depth (z along the optical axis) of a point does not depend on the lens.
#include <vector>

#include "core/camera.h"
#include "core/sensor_frame.h"

namespace trigait::sim {

/// The viewing ray of every pixel centre of an image: the 3D point (camera frame) that pixel
/// (u, v) sees at depth z is z (x_over_z, y_over_z, 1), index v * width_px + u. Through the
/// lens, these are the undistorted normalized coordinates (core::UndistortNormalized, as
/// cv::undistortPoints to 1e-10); for a pinhole, ((u - cx) / fx, (v - cy) / fy).
struct PixelRays {
  int width_px = 0;
  int height_px = 0;
  std::vector<double> x_over_z;
  std::vector<double> y_over_z;

  /// The rays of `k`'s image (intrinsics that pass Problems()).
  static PixelRays Of(const core::CameraIntrinsics& k);
};

class LensDistortion {
 public:
  /// The map for `lens` (which has distortion and passes Problems()); `rays` are its pixels'
  /// rays (PixelRays::Of(lens), computed once by whoever also needs them).
  LensDistortion(const core::CameraIntrinsics& lens, const PixelRays& rays);
  explicit LensDistortion(const core::CameraIntrinsics& lens)
      : LensDistortion(lens, PixelRays::Of(lens)) {}

  /// The pinhole intrinsics to render with: the lens's image size and principal point, a focal
  /// length scaled by render_scale() <= 1, no distortion.
  const core::CameraIntrinsics& render_intrinsics() const { return render_; }
  double render_scale() const { return scale_; }

  /// The distorted image from the pinhole one (both row-major, the lens's size; 0 = nothing).
  void Apply(const std::vector<float>& pinhole_m, std::vector<float>& distorted_m) const;
  /// The same for the pixels of `region` of the distorted image alone (the others of
  /// `distorted_m`, resized to the lens's size if it is not, are left as they were): it reads
  /// the pinhole image within SourceRect(region) only.
  void Apply(const std::vector<float>& pinhole_m, std::vector<float>& distorted_m,
             const core::PixelRect& region) const;
  /// The pinhole pixels that the distorted pixels of `region` take their depth from.
  core::PixelRect SourceRect(const core::PixelRect& region) const;

 private:
  core::CameraIntrinsics lens_;
  core::CameraIntrinsics render_;
  double scale_ = 1.0;
  std::vector<float> map_u_px_;  // per distorted pixel: its ray's column in the pinhole image
  std::vector<float> map_v_px_;
};

}  // namespace trigait::sim
