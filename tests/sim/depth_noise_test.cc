#include "sim/depth_noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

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
  // theta is clamped to [0, 89.9 deg] (the model diverges at 90 deg): 90 deg and beyond give
  // the value at 89.9 deg, a negative angle the value at 0.
  const double at_clamp = AxialNoiseSigmaMm(3.0, 89.9 * kDeg);
  EXPECT_GT(at_clamp, 1000.0);  // 0.1 z^1.5 (89.9 / 0.1)^2 = 420 m: large, finite
  EXPECT_EQ(AxialNoiseSigmaMm(3.0, 90 * kDeg), at_clamp);
  EXPECT_EQ(AxialNoiseSigmaMm(3.0, 3.0), at_clamp);
  EXPECT_EQ(AxialNoiseSigmaMm(3.0, -0.3), AxialNoiseSigmaMm(3.0, 0.0));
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

// Depth of the plane through (0, 0, z0) with normal (nx, ny, -sqrt(1 - nx^2 - ny^2)).
std::vector<float> PlaneWithNormal(const core::CameraIntrinsics& k, double z0, double nx,
                                   double ny) {
  std::vector<float> depth;
  const double nz = -std::sqrt(1.0 - nx * nx - ny * ny);
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      const double rx = (u - k.cx_px) / k.fx_px, ry = (v - k.cy_px) / k.fy_px;
      depth.push_back(static_cast<float>(nz * z0 / (nx * rx + ny * ry + nz)));
    }
  }
  return depth;
}

TEST(DepthNoiseTest, IncidenceOfPlanesTiltedAboutEitherAxisAtEveryCorner) {
  // The angle between the plane's normal and the optical axis, wherever the tangents come
  // from (+u/-u, +v/-v neighbours at the image's edges). Bound 0.05 deg (the estimate's acos
  // is good to 5e-5 rad = 0.003 deg; the rest is float depth).
  const core::CameraIntrinsics k = SmallCamera(16);
  for (const double theta_deg : {20.0, 45.0, 70.0}) {
    const double s = std::sin(theta_deg * kDeg);
    for (const auto& [nx, ny] : {std::pair{0.0, s}, std::pair{0.0, -s},
                                 std::pair{s * std::sqrt(0.5), s * std::sqrt(0.5)}}) {
      const auto depth = PlaneWithNormal(k, 2.0, nx, ny);
      for (const auto& [u, v] : {std::pair{7, 7}, std::pair{0, 0}, std::pair{15, 0},
                                 std::pair{0, 15}, std::pair{15, 15}}) {
        EXPECT_NEAR(EstimateIncidenceRad(depth, k, u, v) / kDeg, theta_deg, 0.05)
            << "n = (" << nx << ", " << ny << ") at (" << u << ", " << v << ")";
      }
    }
  }
}

TEST(DepthNoiseTest, IncidenceOutsideTheImageOrOfAWrongSizedImageIsZero) {
  const core::CameraIntrinsics k = SmallCamera(16);
  const auto depth = Plane(k, 2.0, 45.0 * kDeg);
  ASSERT_NEAR(EstimateIncidenceRad(depth, k, 3, 3) / kDeg, 45.0, 0.05);  // inside: the angle
  EXPECT_EQ(EstimateIncidenceRad(depth, k, -1, 3), 0.0);
  EXPECT_EQ(EstimateIncidenceRad(depth, k, 16, 3), 0.0);
  EXPECT_EQ(EstimateIncidenceRad(depth, k, 3, -1), 0.0);
  EXPECT_EQ(EstimateIncidenceRad(depth, k, 3, 16), 0.0);
  const std::vector<float> short_image(depth.begin(), depth.end() - 1);
  EXPECT_EQ(EstimateIncidenceRad(short_image, k, 3, 3), 0.0);
  // A pixel with no vertical neighbour (a one-row strip) has no normal: 0.
  std::vector<float> strip(256, 0.0f);
  for (int u = 0; u < 16; ++u)
    strip[static_cast<std::size_t>(5 * 16 + u)] = 1.0f + 0.1f * static_cast<float>(u);
  EXPECT_EQ(EstimateIncidenceRad(strip, k, 7, 5), 0.0);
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
  // (Every loop below checks a full image: the size is asserted first.)
  for (double z : {0.3, 0.4999, 4.5001, 6.0}) {
    MakeKinectDepth(Plane(k, z, 0.0), k, DepthNoiseConfig{}, rng, image);
    ASSERT_EQ(image.depth_mm.size(), 100u);
    for (std::uint16_t mm : image.depth_mm) EXPECT_EQ(mm, 0) << z;
  }
  MakeKinectDepth(std::vector<float>(100, 0.0f), k, DepthNoiseConfig{}, rng, image);
  ASSERT_EQ(image.depth_mm.size(), 100u);
  for (std::uint16_t mm : image.depth_mm) EXPECT_EQ(mm, 0);
  // In range without noise: exact rounding.
  DepthNoiseConfig off;
  off.enabled = false;
  MakeKinectDepth(Plane(k, 2.3456, 0.0), k, off, rng, image);
  ASSERT_EQ(image.depth_mm.size(), 100u);
  for (std::uint16_t mm : image.depth_mm) EXPECT_EQ(mm, 2346);
  // A plane at exactly 4.5 m is valid, noisy: sigma 5.32 mm, bound 6 sigma = 32 mm (P < 2e-9
  // per pixel).
  MakeKinectDepth(Plane(k, 4.5, 0.0), k, DepthNoiseConfig{}, rng, image);
  ASSERT_EQ(image.depth_mm.size(), 100u);
  for (std::uint16_t mm : image.depth_mm) EXPECT_NEAR(mm, 4500, 32);
}

// One row of an otherwise 1 m image holding the values around the range's ends.
struct BoundaryImage {
  std::vector<float> depth;
  std::vector<std::uint16_t> expected_mm;  // without noise, for the first row
};
BoundaryImage MakeBoundaryImage(const core::CameraIntrinsics& k) {
  const float kNaN = std::numeric_limits<float>::quiet_NaN();
  const float kInf = std::numeric_limits<float>::infinity();
  const std::vector<std::pair<float, std::uint16_t>> row = {
      {0.5f, 500},                         // exactly min_range_m
      {std::nextafter(0.5f, 1.0f), 500},   // just inside
      {std::nextafter(0.5f, 0.0f), 0},     // just outside
      {4.5f, 4500},                        // exactly max_range_m
      {std::nextafter(4.5f, 0.0f), 4500},  // just inside
      {std::nextafter(4.5f, 5.0f), 0},     // just outside
      {0.0f, 0},                           // no surface
      {-1.0f, 0},                          // nonsense depths
      {kNaN, 0},
      {kInf, 0},
  };
  BoundaryImage image;
  image.depth.assign(static_cast<std::size_t>(k.width_px * k.height_px), 1.0f);
  for (std::size_t u = 0; u < row.size(); ++u) {
    image.depth[u] = row[u].first;
    image.expected_mm.push_back(row[u].second);
  }
  return image;
}

TEST(DepthNoiseTest, RangeEndsAreInclusiveOnTheTrueDepth) {
  const core::CameraIntrinsics k = SmallCamera(16);
  const BoundaryImage boundary = MakeBoundaryImage(k);
  core::Rng rng(3);
  core::DepthImage image;
  // Without noise: exactly the expected millimetres.
  DepthNoiseConfig off;
  off.enabled = false;
  MakeKinectDepth(boundary.depth, k, off, rng, image);
  ASSERT_EQ(image.depth_mm.size(), 256u);
  for (std::size_t u = 0; u < boundary.expected_mm.size(); ++u) {
    EXPECT_EQ(image.depth_mm[u], boundary.expected_mm[u]) << "pixel " << u;
  }
  for (std::size_t i = boundary.expected_mm.size(); i < 256; ++i) {
    EXPECT_EQ(image.depth_mm[i], 1000) << "pixel " << i;
  }
  // With noise: the same pixels are 0 (validity is decided on the true depth) and every valid
  // one has a return near its depth (sigma <= 5.3 mm at theta 0, but the row's jumps are
  // steep slopes: bound only "not 0").
  for (int frame = 0; frame < 20; ++frame) {
    MakeKinectDepth(boundary.depth, k, DepthNoiseConfig{}, rng, image);
    ASSERT_EQ(image.depth_mm.size(), 256u);
    for (std::size_t u = 0; u < boundary.expected_mm.size(); ++u) {
      EXPECT_EQ(image.depth_mm[u] == 0, boundary.expected_mm[u] == 0) << "pixel " << u;
    }
  }
  // A configured range moves the ends with it: [1, 2] m.
  DepthNoiseConfig narrow = off;
  narrow.min_range_m = 1.0;
  narrow.max_range_m = 2.0;
  std::vector<float> depth(256, 1.5f);
  depth[0] = 1.0f;
  depth[1] = std::nextafter(1.0f, 0.0f);
  depth[2] = 2.0f;
  depth[3] = std::nextafter(2.0f, 3.0f);
  depth[4] = 0.5f;  // valid by default, not here
  MakeKinectDepth(depth, k, narrow, rng, image);
  ASSERT_EQ(image.depth_mm.size(), 256u);
  EXPECT_EQ(image.depth_mm[0], 1000);
  EXPECT_EQ(image.depth_mm[1], 0);
  EXPECT_EQ(image.depth_mm[2], 2000);
  EXPECT_EQ(image.depth_mm[3], 0);
  EXPECT_EQ(image.depth_mm[4], 0);
  EXPECT_EQ(image.depth_mm[5], 1500);
}

TEST(DepthNoiseTest, NoiseOffRoundsHalvesUp) {
  // Depths whose millimetres are exact halves in binary (z = j / 16 m): 562.5 -> 563,
  // 687.5 -> 688, 4437.5 -> 4438; one float below a half rounds down; 2.3456f is 2345.59989 mm.
  const core::CameraIntrinsics k = SmallCamera(16);
  const std::vector<std::pair<float, std::uint16_t>> cases = {
      {0.5625f, 563},
      {std::nextafter(0.5625f, 0.0f), 562},
      {0.6875f, 688},
      {4.4375f, 4438},
      {std::nextafter(4.4375f, 0.0f), 4437},
      {2.3456f, 2346},
      {1.0f, 1000},
      {3.9995f, 4000}};  // 3.9995f is 3999.50004 mm
  std::vector<float> depth(256, 2.0f);
  for (std::size_t i = 0; i < cases.size(); ++i) depth[i] = cases[i].first;
  DepthNoiseConfig off;
  off.enabled = false;
  core::Rng rng(1);
  core::DepthImage image;
  MakeKinectDepth(depth, k, off, rng, image);
  ASSERT_EQ(image.depth_mm.size(), 256u);
  EXPECT_EQ(image.width_px, 16);
  EXPECT_EQ(image.height_px, 16);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(image.depth_mm[i], cases[i].second) << "depth " << cases[i].first;
  }
  EXPECT_EQ(image.depth_mm[200], 2000);
}

// The normal draw MakeKinectDepth uses for pixel number `index` of an image whose pixels are
// all valid: one Normal01 per valid pixel, row-major.
double NthNormal(std::uint64_t seed, int index) {
  core::Rng rng(seed);
  double n = 0.0;
  for (int i = 0; i <= index; ++i) n = rng.Normal01();
  return n;
}

TEST(DepthNoiseTest, IncidenceIsCappedAtMaxIncidenceDeg) {
  // Planes through 1 m at the principal point (7, 7) of a 16 x 16 image, tilted 70, 82 and 87
  // deg; every pixel is in range, so the principal point takes the 120th normal draw
  // (7 * 16 + 7 = 119 before it). Beyond the 80 deg cap both steep planes get exactly
  // sigma(1 m, 80 deg) = 7.70 mm; the 70 deg plane sigma(1 m, 70 deg) = 2.53 mm.
  const core::CameraIntrinsics k = SmallCamera(16);
  constexpr std::uint64_t kSeed = 5;
  const double n = NthNormal(kSeed, 7 * 16 + 7);
  ASSERT_GT(std::abs(n), 0.5) << "pick a seed whose draw separates the sigmas";
  const auto centre_mm = [&](double theta_deg, double cap_deg) {
    const auto depth = Plane(k, 1.0, theta_deg * kDeg);
    for (const float z : depth) EXPECT_TRUE(z >= 0.5f && z <= 4.5f) << theta_deg;  // all valid
    EXPECT_EQ(depth[7 * 16 + 7], 1.0f);
    DepthNoiseConfig config;
    config.max_incidence_deg = cap_deg;
    core::Rng rng(kSeed);
    core::DepthImage image;
    MakeKinectDepth(depth, k, config, rng, image);
    return static_cast<double>(image.At(7, 7));
  };
  const double at_cap_mm = 1000.0 + AxialNoiseSigmaMm(1.0, 80.0 * kDeg) * n;
  EXPECT_NEAR(centre_mm(82.0, 80.0), at_cap_mm, 0.5);
  EXPECT_EQ(centre_mm(87.0, 80.0), centre_mm(82.0, 80.0));
  // Below the cap the estimated angle is used (to the estimate's 5e-5 rad).
  EXPECT_NEAR(centre_mm(70.0, 80.0), 1000.0 + AxialNoiseSigmaMm(1.0, 70.0 * kDeg) * n, 0.6);
  EXPECT_GT(std::abs(centre_mm(70.0, 80.0) - at_cap_mm), 2.0);
  // The cap is the configured one: 60 deg caps the 70 deg plane, 85 deg does not cap 82.
  EXPECT_NEAR(centre_mm(70.0, 60.0), 1000.0 + AxialNoiseSigmaMm(1.0, 60.0 * kDeg) * n, 0.5);
  EXPECT_NEAR(centre_mm(82.0, 85.0), 1000.0 + AxialNoiseSigmaMm(1.0, 82.0 * kDeg) * n, 0.6);
}

TEST(DepthNoiseTest, NoiseNeverTurnsAValidPixelIntoNoReturnOrWraps) {
  const core::CameraIntrinsics k = SmallCamera(16);
  core::Rng rng(9);
  core::DepthImage image;
  // A pixel at 0.6 m next to one at 4.4 m (everything else empty, one vertical neighbour at
  // 0.6 m): an incidence near 90 deg, capped at 89 deg, sigma(0.6 m, 89 deg) = 370 mm. A
  // draw below -1.62 (5.3 %) would give < 0.5 mm: the output is then 1 mm, never 0 ("no
  // return"). 400 frames: 21 such expected, P(none) = 1e-9.
  std::vector<float> steep(256, 0.0f);
  steep[7 * 16 + 7] = 0.6f;
  steep[7 * 16 + 8] = 4.4f;
  steep[8 * 16 + 7] = 0.6f;
  DepthNoiseConfig config;
  config.max_incidence_deg = 89.0;
  int clamped_low = 0;
  for (int frame = 0; frame < 400; ++frame) {
    MakeKinectDepth(steep, k, config, rng, image);
    ASSERT_EQ(image.depth_mm.size(), 256u);
    EXPECT_GE(image.At(7, 7), 1);
    clamped_low += image.At(7, 7) == 1;
  }
  EXPECT_GT(clamped_low, 0);
  // A frontal plane at 64.9 m (range up to 64.99 m): sigma 1233 mm, so 30 % of the draws
  // exceed 65535 mm; they are clamped to 65535, never wrapped to small values: all outputs
  // within 6 sigma below (57500) and at most 65535.
  DepthNoiseConfig far = DepthNoiseConfig{};
  far.max_range_m = 64.99;
  MakeKinectDepth(std::vector<float>(256, 64.9f), k, far, rng, image);
  ASSERT_EQ(image.depth_mm.size(), 256u);
  int clamped_high = 0;
  for (const std::uint16_t mm : image.depth_mm) {
    EXPECT_GE(mm, 57'500);
    clamped_high += mm == 65'535;
  }
  // 256 pixels at P = 0.30: 77 expected, binomial sd 7.3; bound 5 sd.
  EXPECT_NEAR(clamped_high, 77, 37);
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

// The depth noise's configuration problems: the cap within the model's own clamp (89.9 deg),
// ranges that fit uint16 millimetres.
TEST(DepthNoiseTest, ConfigProblemsNameTheField) {
  DepthNoiseConfig config;
  EXPECT_TRUE(config.Problems().empty());
  config.max_incidence_deg = 89.9;
  config.max_range_m = 65.0;
  EXPECT_TRUE(config.Problems().empty());
  config.max_incidence_deg = 90.0;
  config.max_range_m = 65.6;
  ASSERT_EQ(config.Problems().size(), 2u);
  EXPECT_EQ(config.Problems()[0].field, "max_incidence_deg");
  EXPECT_EQ(config.Problems()[1].field, "max_range_m");
  config = {};
  config.min_range_m = config.max_range_m;
  ASSERT_EQ(config.Problems().size(), 1u);
  EXPECT_EQ(config.Problems()[0].message, "must be larger than min_range_m");
}

}  // namespace
}  // namespace trigait::sim
