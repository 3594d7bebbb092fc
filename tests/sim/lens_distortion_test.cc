#include "sim/lens_distortion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace trigait::sim {
namespace {

// The Kinect v2 factory example's lens (SENSOR_MODEL.md).
core::CameraIntrinsics FactoryLens() {
  core::CameraIntrinsics k;
  k.k1 = 0.0905474;
  k.k2 = -0.26819;
  k.k3 = 0.0950862;
  return k;
}

// The pinhole rendering covers every distorted pixel's ray: an image of ones comes out all
// ones (no pixel without a source), and the render's focal length is the lens's, scaled down
// (the factory lens's corners look further out than a pinhole of its focal length would).
TEST(LensDistortionTest, ThePinholeRenderingCoversEveryPixel) {
  const core::CameraIntrinsics lens = FactoryLens();
  const LensDistortion distortion(lens);
  EXPECT_LT(distortion.render_scale(), 1.0);
  EXPECT_GT(distortion.render_scale(), 0.8);
  EXPECT_FALSE(distortion.render_intrinsics().HasDistortion());
  EXPECT_EQ(distortion.render_intrinsics().cx_px, lens.cx_px);
  const std::vector<float> ones(static_cast<std::size_t>(lens.width_px * lens.height_px), 1.0f);
  std::vector<float> out;
  distortion.Apply(ones, out);
  ASSERT_EQ(out.size(), ones.size());
  for (std::size_t i = 0; i < out.size(); ++i) ASSERT_EQ(out[i], 1.0f) << "pixel " << i;
}

// Each distorted pixel takes the pinhole pixel on its own ray: with the pinhole image holding
// each pixel's own index, the index found at distorted pixel (u, v) is a pinhole pixel whose
// ray, distorted by core's Brown-Conrady model, lands within the nearest-neighbour rounding of
// (u, v): half a pinhole pixel per axis, 0.5 / render_scale lens pixels, times the lens's local
// magnification (rho(r) / r = 1 + k1 r^2 + ... peaks at 1.008 here) and its cross terms: bound
// 5 % over 0.5 / render_scale; measured 0.551 px.
TEST(LensDistortionTest, EachPixelTakesTheDepthOnItsOwnRay) {
  const core::CameraIntrinsics lens = FactoryLens();
  const LensDistortion distortion(lens);
  const core::CameraIntrinsics& pinhole = distortion.render_intrinsics();
  const int w = lens.width_px;
  std::vector<float> index(static_cast<std::size_t>(w * lens.height_px));
  for (std::size_t i = 0; i < index.size(); ++i) index[i] = static_cast<float>(i);
  std::vector<float> out;
  distortion.Apply(index, out);
  const double tolerance_px = 1.05 * 0.5 / distortion.render_scale();
  double worst_px = 0.0;
  for (int v = 0; v < lens.height_px; v += 7) {
    for (int u = 0; u < w; u += 7) {
      const auto source = static_cast<int>(out[static_cast<std::size_t>(v * w + u)]);
      const double x = (source % w - pinhole.cx_px) / pinhole.fx_px;
      const double y = (source / w - pinhole.cy_px) / pinhole.fy_px;
      double u_d = 0.0, v_d = 0.0;
      core::ProjectToPixel(lens, {x, y, 1.0}, u_d, v_d);
      worst_px = std::max({worst_px, std::abs(u_d - u), std::abs(v_d - v)});
    }
  }
  EXPECT_LE(worst_px, tolerance_px);
  // The lens moves pixels: near the corners the distorted pixel's source is not the pinhole's.
  EXPECT_NE(static_cast<int>(out[0]), 0);
}

TEST(LensDistortionTest, RefusesABadLensOrImage) {
  core::CameraIntrinsics folding = FactoryLens();
  folding.k3 = 0.0;
  EXPECT_THROW(LensDistortion{folding}, std::invalid_argument);
  const LensDistortion distortion(FactoryLens());
  std::vector<float> out;
  EXPECT_THROW(distortion.Apply(std::vector<float>(10, 1.0f), out), std::invalid_argument);
}

}  // namespace
}  // namespace trigait::sim
