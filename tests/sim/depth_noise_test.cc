#include "sim/depth_noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace trigait::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A small camera with the Kinect's focal length and the principal point on pixel (c, c).
core::CameraIntrinsics SmallCamera(int size) {
  core::CameraIntrinsics k;
  k.width_px = k.height_px = size;
  k.cx_px = k.cy_px = (size - 1) / 2;
  return k;
}

// Depth of the plane through (0, 0, z0) whose normal is tilted by theta about the camera's
// vertical axis: n = (sin theta, 0, -cos theta); along pixel ray r, z = (n . p0) / (n . r).
std::vector<float> Plane(const core::CameraIntrinsics& k, double z0, double theta) {
  std::vector<float> depth;
  const double n[3] = {std::sin(theta), 0.0, -std::cos(theta)};
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      const double r[3] = {(u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0};
      depth.push_back(static_cast<float>(n[2] * z0 / (n[0] * r[0] + n[1] * r[1] + n[2] * r[2])));
    }
  }
  return depth;
}

TEST(DepthNoiseTest, FankhauserSigmaValues) {
  // SENSOR_MODEL.md: 1.30 / 1.70 / 2.70 / 4.30 / 5.32 mm at 1 / 2 / 3 / 4 / 4.5 m (theta 0);
  // at 3 m: 4.78 mm at 60 deg, 15.69 mm at 75 deg.
  EXPECT_NEAR(AxialNoiseSigmaMm(1.0, 0.0), 1.30, 0.005);
  EXPECT_NEAR(AxialNoiseSigmaMm(2.0, 0.0), 1.70, 0.005);
  EXPECT_NEAR(AxialNoiseSigmaMm(3.0, 0.0), 2.70, 0.005);
  EXPECT_NEAR(AxialNoiseSigmaMm(4.0, 0.0), 4.30, 0.005);
  EXPECT_NEAR(AxialNoiseSigmaMm(4.5, 0.0), 5.32, 0.01);
  EXPECT_NEAR(AxialNoiseSigmaMm(3.0, 60 * kDeg), 4.78, 0.01);
  EXPECT_NEAR(AxialNoiseSigmaMm(3.0, 75 * kDeg), 15.69, 0.01);
  EXPECT_TRUE(std::isfinite(AxialNoiseSigmaMm(3.0, 90 * kDeg)));
}

TEST(DepthNoiseTest, IncidenceFromGradients) {
  const core::CameraIntrinsics k = SmallCamera(9);
  for (double theta_deg : {0.0, 30.0, 60.0, 75.0}) {
    const auto depth = Plane(k, 3.0, theta_deg * kDeg);
    EXPECT_NEAR(EstimateIncidenceRad(depth, k, 4, 4) / kDeg, theta_deg, 0.05);
    EXPECT_NEAR(EstimateIncidenceRad(depth, k, 0, 8) / kDeg, theta_deg, 0.05);  // a corner
  }
  // A silhouette edge (a step to the far background) is not a slant.
  std::vector<float> step(81, 2.0f);
  for (int v = 0; v < 9; ++v) step[static_cast<std::size_t>(v * 9 + 5)] = 4.0f;
  EXPECT_NEAR(EstimateIncidenceRad(step, k, 4, 4), 0.0, 1e-6);
  std::vector<float> empty(81, 0.0f);
  empty[40] = 2.0f;
  EXPECT_EQ(EstimateIncidenceRad(empty, k, 4, 4), 0.0);
}

// Temporal standard deviation of the uint16 output per pixel, pooled over pixels. Output is
// rounded to whole mm, which adds variance 1/12 mm^2 (Sheppard): expected sqrt(sigma^2 + 1/12).
// Bound: 20x20 pixels x 400 frames = 160000 samples, relative standard error of the std
// ~ 1/sqrt(2 N) = 0.18 %: within 1 % of the expectation, within 5 % of the table value.
TEST(DepthNoiseTest, TemporalStdOnFrontalPlanes) {
  const core::CameraIntrinsics k = SmallCamera(20);
  const double table[][2] = {{1.0, 1.30}, {2.0, 1.70}, {3.0, 2.70}, {4.5, 5.32}};
  core::Rng rng(42);
  for (const auto& [z, sigma] : table) {
    const auto depth = Plane(k, z, 0.0);
    std::vector<double> sum(depth.size()), sum2(depth.size());
    constexpr int kFrames = 400;
    core::DepthImage image;
    for (int f = 0; f < kFrames; ++f) {
      MakeKinectDepth(depth, k, DepthNoiseConfig{}, rng, image);
      for (std::size_t i = 0; i < depth.size(); ++i) {
        const double d = image.depth_mm[i] - 1000.0 * z;
        sum[i] += d;
        sum2[i] += d * d;
      }
    }
    double variance = 0.0;
    for (std::size_t i = 0; i < depth.size(); ++i) {
      const double mean = sum[i] / kFrames;
      variance += (sum2[i] / kFrames - mean * mean) * kFrames / (kFrames - 1);
    }
    const double measured = std::sqrt(variance / static_cast<double>(depth.size()));
    EXPECT_NEAR(measured, std::sqrt(sigma * sigma + 1.0 / 12.0), 0.01 * sigma) << "z = " << z;
    EXPECT_NEAR(measured, sigma, 0.05 * sigma) << "z = " << z;
  }
}

// 3 m at 60 / 75 deg: 4.78 / 15.69 mm at the principal point (where z = 3 m exactly).
// Bound: 20000 frames, relative standard error 0.5 %; checked within 3 %.
TEST(DepthNoiseTest, TemporalStdOnSlantedPlanes) {
  const core::CameraIntrinsics k = SmallCamera(9);
  core::Rng rng(7);
  for (const auto& [theta_deg, sigma] : {std::pair{60.0, 4.78}, std::pair{75.0, 15.69}}) {
    const auto depth = Plane(k, 3.0, theta_deg * kDeg);
    double sum = 0.0, sum2 = 0.0;
    constexpr int kFrames = 20000;
    core::DepthImage image;
    for (int f = 0; f < kFrames; ++f) {
      MakeKinectDepth(depth, k, DepthNoiseConfig{}, rng, image);
      const double d = image.depth_mm[40] - 3000.0;
      sum += d;
      sum2 += d * d;
    }
    const double mean = sum / kFrames;
    const double measured = std::sqrt(sum2 / kFrames - mean * mean);
    EXPECT_NEAR(measured, sigma, 0.03 * sigma) << theta_deg << " deg";
    EXPECT_NEAR(mean, 0.0, 4 * sigma / std::sqrt(kFrames));  // unbiased
  }
}

TEST(DepthNoiseTest, OutsideRangeIsExactlyZero) {
  const core::CameraIntrinsics k = SmallCamera(10);
  core::Rng rng(1);
  core::DepthImage image;
  for (double z : {0.3, 0.4999, 4.5001, 6.0}) {
    MakeKinectDepth(Plane(k, z, 0.0), k, DepthNoiseConfig{}, rng, image);
    for (std::uint16_t mm : image.depth_mm) EXPECT_EQ(mm, 0) << z;
  }
  MakeKinectDepth(std::vector<float>(100, 0.0f), k, DepthNoiseConfig{}, rng, image);
  for (std::uint16_t mm : image.depth_mm) EXPECT_EQ(mm, 0);
  // In range without noise: exact rounding.
  DepthNoiseConfig off;
  off.enabled = false;
  MakeKinectDepth(Plane(k, 2.3456, 0.0), k, off, rng, image);
  for (std::uint16_t mm : image.depth_mm) EXPECT_EQ(mm, 2346);
  MakeKinectDepth(Plane(k, 4.5, 0.0), k, DepthNoiseConfig{}, rng, image);
  for (std::uint16_t mm : image.depth_mm) EXPECT_GT(mm, 4400);
}

TEST(DepthNoiseTest, Determinism) {
  const core::CameraIntrinsics k = SmallCamera(16);
  const auto depth = Plane(k, 2.5, 30 * kDeg);
  core::DepthImage a, b, c;
  core::Rng r1(99), r2(99), r3(100);
  MakeKinectDepth(depth, k, DepthNoiseConfig{}, r1, a);
  MakeKinectDepth(depth, k, DepthNoiseConfig{}, r2, b);
  MakeKinectDepth(depth, k, DepthNoiseConfig{}, r3, c);
  EXPECT_EQ(a.depth_mm, b.depth_mm);
  EXPECT_NE(a.depth_mm, c.depth_mm);
}

TEST(DepthNoiseTest, RejectsBadInput) {
  const core::CameraIntrinsics k = SmallCamera(4);
  core::Rng rng(1);
  core::DepthImage image;
  EXPECT_THROW(MakeKinectDepth(std::vector<float>(15, 1.0f), k, DepthNoiseConfig{}, rng, image),
               std::invalid_argument);
  DepthNoiseConfig bad;
  bad.max_range_m = 0.1;
  EXPECT_THROW(MakeKinectDepth(std::vector<float>(16, 1.0f), k, bad, rng, image),
               std::invalid_argument);
}

}  // namespace
}  // namespace trigait::sim
