#include "sim/lens_distortion.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace trigait::sim {

LensDistortion::LensDistortion(const core::CameraIntrinsics& lens) : lens_(lens) {
  core::ThrowIfInvalid("lens", lens.Problems());
  const int w = lens.width_px;
  const int h = lens.height_px;
  // The undistorted normalized coordinates of every pixel centre (iterated to 1e-12; OpenCV's
  // default stops after 5 iterations).
  std::vector<cv::Point2d> pixels;
  pixels.reserve(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) pixels.emplace_back(u, v);
  }
  std::vector<cv::Point2d> rays;
  cv::undistortPoints(
      pixels, rays,
      cv::Matx33d(lens.fx_px, 0.0, lens.cx_px, 0.0, lens.fy_px, lens.cy_px, 0.0, 0.0, 1.0),
      cv::Matx<double, 1, 5>(lens.k1, lens.k2, lens.p1, lens.p2, lens.k3), cv::noArray(),
      cv::noArray(), cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  // The pinhole image spans x in [-(cx + 0.5), w - 0.5 - cx] / f' (and so for y): the largest
  // f' <= f (scale <= 1) that still holds every ray, with a tenth of a pixel to spare.
  double scale = 1.0;
  for (const cv::Point2d& ray : rays) {
    const double x_px = ray.x * lens.fx_px;  // the ray's offset at the lens's focal length
    const double y_px = ray.y * lens.fy_px;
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
  map_u_px_.resize(rays.size());
  map_v_px_.resize(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) {
    map_u_px_[i] = static_cast<float>(render_.fx_px * rays[i].x + render_.cx_px);
    map_v_px_[i] = static_cast<float>(render_.fy_px * rays[i].y + render_.cy_px);
  }
}

void LensDistortion::Apply(const std::vector<float>& pinhole_m,
                           std::vector<float>& distorted_m) const {
  const int w = lens_.width_px;
  const int h = lens_.height_px;
  const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  if (pinhole_m.size() != pixels) {
    throw std::invalid_argument("lens: the pinhole image has " + std::to_string(pinhole_m.size()) +
                                " pixels, the lens " + std::to_string(pixels));
  }
  distorted_m.resize(pixels);
  // cv::Mat views of the buffers (no copies); nearest neighbour, 0 outside the pinhole image.
  const cv::Mat source(h, w, CV_32FC1, const_cast<float*>(pinhole_m.data()));
  cv::Mat target(h, w, CV_32FC1, distorted_m.data());
  const cv::Mat map_u(h, w, CV_32FC1, const_cast<float*>(map_u_px_.data()));
  const cv::Mat map_v(h, w, CV_32FC1, const_cast<float*>(map_v_px_.data()));
  cv::remap(source, target, map_u, map_v, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
}

}  // namespace trigait::sim
