#include "sim/lens_distortion.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace trigait::sim {

PixelRays PixelRays::Of(const core::CameraIntrinsics& k) {
  if (k.width_px < 1 || k.height_px < 1 || !(k.fx_px > 0.0) || !(k.fy_px > 0.0)) {
    throw std::invalid_argument("pixel rays: the camera needs a positive size and focal length");
  }
  PixelRays rays;
  rays.width_px = k.width_px;
  rays.height_px = k.height_px;
  const std::size_t count =
      static_cast<std::size_t>(k.width_px) * static_cast<std::size_t>(k.height_px);
  rays.x_over_z.resize(count);
  rays.y_over_z.resize(count);
  // The undistorted normalized coordinates of every pixel centre, by the model's own inverse
  // (core::UndistortNormalized: Newton to 1e-14, equal to OpenCV's undistortPoints iterated to
  // 1e-12 within 1e-10, tested; the identity for a pinhole): 18.6 ms for a 512 x 424 image,
  // OpenCV's 73.2 ms (build/sim_bench --benchmark_filter=PixelRays, 2026-12-22).
  std::size_t i = 0;
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u, ++i) {
      core::UndistortNormalized(k, (u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px,
                                rays.x_over_z[i], rays.y_over_z[i]);
    }
  }
  return rays;
}

LensDistortion::LensDistortion(const core::CameraIntrinsics& lens, const PixelRays& rays)
    : lens_(lens) {
  core::ThrowIfInvalid("lens", lens.Problems());
  const int w = lens.width_px;
  const int h = lens.height_px;
  if (rays.width_px != w || rays.height_px != h) {
    throw std::invalid_argument("lens: the pixel rays are for another image size");
  }
  // The pinhole image spans x in [-(cx + 0.5), w - 0.5 - cx] / f' (and so for y): the largest
  // f' <= f (scale <= 1) that still holds every ray, with a tenth of a pixel to spare.
  double scale = 1.0;
  const std::size_t count = rays.x_over_z.size();
  for (std::size_t i = 0; i < count; ++i) {
    const double x_px = rays.x_over_z[i] * lens.fx_px;  // the ray's offset at the lens's focal
    const double y_px = rays.y_over_z[i] * lens.fy_px;  // length
    if (x_px < 0.0) scale = std::min(scale, (lens.cx_px + 0.4) / -x_px);
    if (x_px > 0.0) scale = std::min(scale, (w - 0.6 - lens.cx_px) / x_px);
    if (y_px < 0.0) scale = std::min(scale, (lens.cy_px + 0.4) / -y_px);
    if (y_px > 0.0) scale = std::min(scale, (h - 0.6 - lens.cy_px) / y_px);
  }
  scale_ = scale;
  render_ = lens;
  render_.fx_px = lens.fx_px * scale;
  render_.fy_px = lens.fy_px * scale;
  render_.k1 = render_.k2 = render_.k3 = render_.p1 = render_.p2 = 0.0;
  // Each distorted pixel's position in the pinhole image.
  map_u_px_.resize(count);
  map_v_px_.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    map_u_px_[i] = static_cast<float>(render_.fx_px * rays.x_over_z[i] + render_.cx_px);
    map_v_px_[i] = static_cast<float>(render_.fy_px * rays.y_over_z[i] + render_.cy_px);
  }
}

void LensDistortion::Apply(const std::vector<float>& pinhole_m,
                           std::vector<float>& distorted_m) const {
  Apply(pinhole_m, distorted_m, core::PixelRect::Whole(lens_.width_px, lens_.height_px));
}

core::PixelRect LensDistortion::SourceRect(const core::PixelRect& requested) const {
  const int w = lens_.width_px;
  const int h = lens_.height_px;
  const core::PixelRect region = requested.Grown(0, w, h);
  if (region.Empty()) return region;
  // The nearest pinhole pixel of each distorted one is its map position rounded (cv::remap's
  // INTER_NEAREST); a pixel to spare on each side for the rounding of equal halves.
  float u_min = static_cast<float>(w), v_min = static_cast<float>(h), u_max = -1.0f, v_max = -1.0f;
  for (int v = region.v0; v <= region.v1; ++v) {
    const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(w);
    for (int u = region.u0; u <= region.u1; ++u) {
      const std::size_t i = row + static_cast<std::size_t>(u);
      u_min = std::min(u_min, map_u_px_[i]);
      u_max = std::max(u_max, map_u_px_[i]);
      v_min = std::min(v_min, map_v_px_[i]);
      v_max = std::max(v_max, map_v_px_[i]);
    }
  }
  const core::PixelRect source{
      static_cast<int>(std::floor(u_min)), static_cast<int>(std::floor(v_min)),
      static_cast<int>(std::ceil(u_max)), static_cast<int>(std::ceil(v_max))};
  return source.Grown(1, w, h);
}

void LensDistortion::Apply(const std::vector<float>& pinhole_m, std::vector<float>& distorted_m,
                           const core::PixelRect& requested) const {
  const int w = lens_.width_px;
  const int h = lens_.height_px;
  const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  if (pinhole_m.size() != pixels) {
    throw std::invalid_argument("lens: the pinhole image has " + std::to_string(pinhole_m.size()) +
                                " pixels, the lens " + std::to_string(pixels));
  }
  if (distorted_m.size() != pixels) distorted_m.assign(pixels, 0.0f);
  const core::PixelRect region = requested.Grown(0, w, h);
  if (region.Empty()) return;
  // cv::Mat views of the buffers (no copies), the region's rows and columns of the target and
  // the maps (which hold absolute pinhole positions); nearest neighbour, 0 outside the image.
  const cv::Rect roi(region.u0, region.v0, region.u1 - region.u0 + 1, region.v1 - region.v0 + 1);
  const cv::Mat source(h, w, CV_32FC1, const_cast<float*>(pinhole_m.data()));
  cv::Mat target = cv::Mat(h, w, CV_32FC1, distorted_m.data())(roi);
  const cv::Mat map_u = cv::Mat(h, w, CV_32FC1, const_cast<float*>(map_u_px_.data()))(roi);
  const cv::Mat map_v = cv::Mat(h, w, CV_32FC1, const_cast<float*>(map_v_px_.data()))(roi);
  cv::remap(source, target, map_u, map_v, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
}

}  // namespace trigait::sim
