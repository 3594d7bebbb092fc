#include "sim/depth_noise.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

namespace trigait::sim {
namespace {

// The draws of successive frames of one counter-based stream, as the simulated sensor's.
class FrameDraws {
 public:
  explicit FrameDraws(std::uint64_t seed) : stream_(seed, "test frames") {}
  core::CounterRng Next() { return stream_.ForItem(next_++); }

 private:
  core::CounterRng stream_;
  std::uint64_t next_ = 0;
};

constexpr double kDeg = std::numbers::pi / 180.0;

// A small camera with the Kinect's focal length and the principal point on pixel (c, c).
core::CameraIntrinsics SmallCamera(int size) {
  core::CameraIntrinsics k = core::CameraIntrinsics::Pinhole();
  k.width_px = k.height_px = size;
  k.cx_px = k.cy_px = (size - 1) / 2;
  return k;
}

// The axial noise and the range alone: no flying pixels, no edge filter (their own tests below).
DepthNoiseConfig AxialNoiseOnly() {
  DepthNoiseConfig config;
  config.flying_pixels.enabled = false;
  config.edge_filter.enabled = false;
  return config;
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
    EXPECT_NEAR(EstimateIncidenceRad(depth, PixelRays::Of(k), 4, 4) / kDeg, theta_deg, 0.05);
    EXPECT_NEAR(EstimateIncidenceRad(depth, PixelRays::Of(k), 0, 8) / kDeg, theta_deg, 0.05);  // a corner
  }
  // A silhouette edge (a step to the far background) is not a slant.
  std::vector<float> step(81, 2.0f);
  for (int v = 0; v < 9; ++v) step[static_cast<std::size_t>(v * 9 + 5)] = 4.0f;
  EXPECT_NEAR(EstimateIncidenceRad(step, PixelRays::Of(k), 4, 4), 0.0, 1e-6);
  std::vector<float> empty(81, 0.0f);
  empty[40] = 2.0f;
  EXPECT_EQ(EstimateIncidenceRad(empty, PixelRays::Of(k), 4, 4), 0.0);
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
        EXPECT_NEAR(EstimateIncidenceRad(depth, PixelRays::Of(k), u, v) / kDeg, theta_deg, 0.05)
            << "n = (" << nx << ", " << ny << ") at (" << u << ", " << v << ")";
      }
    }
  }
}

TEST(DepthNoiseTest, IncidenceOutsideTheImageOrOfAWrongSizedImageIsZero) {
  const core::CameraIntrinsics k = SmallCamera(16);
  const auto depth = Plane(k, 2.0, 45.0 * kDeg);
  ASSERT_NEAR(EstimateIncidenceRad(depth, PixelRays::Of(k), 3, 3) / kDeg, 45.0, 0.05);  // inside: the angle
  EXPECT_EQ(EstimateIncidenceRad(depth, PixelRays::Of(k), -1, 3), 0.0);
  EXPECT_EQ(EstimateIncidenceRad(depth, PixelRays::Of(k), 16, 3), 0.0);
  EXPECT_EQ(EstimateIncidenceRad(depth, PixelRays::Of(k), 3, -1), 0.0);
  EXPECT_EQ(EstimateIncidenceRad(depth, PixelRays::Of(k), 3, 16), 0.0);
  const std::vector<float> short_image(depth.begin(), depth.end() - 1);
  EXPECT_EQ(EstimateIncidenceRad(short_image, PixelRays::Of(k), 3, 3), 0.0);
  // A pixel with no vertical neighbour (a one-row strip) has no normal: 0.
  std::vector<float> strip(256, 0.0f);
  for (int u = 0; u < 16; ++u)
    strip[static_cast<std::size_t>(5 * 16 + u)] = 1.0f + 0.1f * static_cast<float>(u);
  EXPECT_EQ(EstimateIncidenceRad(strip, PixelRays::Of(k), 7, 5), 0.0);
}

// Temporal standard deviation of the uint16 output per pixel, pooled over pixels. Output is
// rounded to whole mm, which adds variance 1/12 mm^2 (Sheppard): expected sqrt(sigma^2 + 1/12).
// Bound: 20x20 pixels x 400 frames = 160000 samples, relative standard error of the std
// ~ 1/sqrt(2 N) = 0.18 %: within 1 % of the expectation, within 5 % of the table value.
TEST(DepthNoiseTest, TemporalStdOnFrontalPlanes) {
  const core::CameraIntrinsics k = SmallCamera(20);
  const double table[][2] = {{1.0, 1.30}, {2.0, 1.70}, {3.0, 2.70}, {4.5, 5.32}};
  FrameDraws rng(42);
  for (const auto& [z, sigma] : table) {
    const auto depth = Plane(k, z, 0.0);
    std::vector<double> sum(depth.size()), sum2(depth.size());
    constexpr int kFrames = 400;
    core::DepthImage image;
    for (int f = 0; f < kFrames; ++f) {
      MakeKinectDepth(depth, PixelRays::Of(k), AxialNoiseOnly(), rng.Next(), image);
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
  FrameDraws rng(7);
  for (const auto& [theta_deg, sigma] : {std::pair{60.0, 4.78}, std::pair{75.0, 15.69}}) {
    const auto depth = Plane(k, 3.0, theta_deg * kDeg);
    double sum = 0.0, sum2 = 0.0;
    constexpr int kFrames = 20000;
    core::DepthImage image;
    for (int f = 0; f < kFrames; ++f) {
      MakeKinectDepth(depth, PixelRays::Of(k), AxialNoiseOnly(), rng.Next(), image);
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
  FrameDraws rng(1);
  core::DepthImage image;
  // (Every loop below checks a full image: the size is asserted first.)
  for (double z : {0.3, 0.4999, 4.5001, 6.0}) {
    MakeKinectDepth(Plane(k, z, 0.0), PixelRays::Of(k), AxialNoiseOnly(), rng.Next(), image);
    ASSERT_EQ(image.depth_mm.size(), 100u);
    for (std::uint16_t mm : image.depth_mm) EXPECT_EQ(mm, 0) << z;
  }
  MakeKinectDepth(std::vector<float>(100, 0.0f), PixelRays::Of(k), AxialNoiseOnly(), rng.Next(), image);
  ASSERT_EQ(image.depth_mm.size(), 100u);
  for (std::uint16_t mm : image.depth_mm) EXPECT_EQ(mm, 0);
  // In range without noise: exact rounding.
  DepthNoiseConfig off = AxialNoiseOnly();
  off.enabled = false;
  MakeKinectDepth(Plane(k, 2.3456, 0.0), PixelRays::Of(k), off, rng.Next(), image);
  ASSERT_EQ(image.depth_mm.size(), 100u);
  for (std::uint16_t mm : image.depth_mm) EXPECT_EQ(mm, 2346);
  // A plane at exactly 4.5 m is valid, noisy: sigma 5.32 mm, bound 6 sigma = 32 mm (P < 2e-9
  // per pixel).
  MakeKinectDepth(Plane(k, 4.5, 0.0), PixelRays::Of(k), AxialNoiseOnly(), rng.Next(), image);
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
  FrameDraws rng(3);
  core::DepthImage image;
  // Without noise: exactly the expected millimetres.
  DepthNoiseConfig off = AxialNoiseOnly();
  off.enabled = false;
  MakeKinectDepth(boundary.depth, PixelRays::Of(k), off, rng.Next(), image);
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
    MakeKinectDepth(boundary.depth, PixelRays::Of(k), AxialNoiseOnly(), rng.Next(), image);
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
  MakeKinectDepth(depth, PixelRays::Of(k), narrow, rng.Next(), image);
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
  DepthNoiseConfig off = AxialNoiseOnly();
  off.enabled = false;
  FrameDraws rng(1);
  core::DepthImage image;
  MakeKinectDepth(depth, PixelRays::Of(k), off, rng.Next(), image);
  ASSERT_EQ(image.depth_mm.size(), 256u);
  EXPECT_EQ(image.width_px, 16);
  EXPECT_EQ(image.height_px, 16);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(image.depth_mm[i], cases[i].second) << "depth " << cases[i].first;
  }
  EXPECT_EQ(image.depth_mm[200], 2000);
}

// The normal draw MakeKinectDepth uses for pixel number `index` of the first frame of
// FrameDraws(seed): pixel i's draw of the frame's counter-based stream.
double NthNormal(std::uint64_t seed, int index) {
  return FrameDraws(seed).Next().Draw(static_cast<std::uint32_t>(index)).normal;
}

TEST(DepthNoiseTest, IncidenceIsCappedAtMaxIncidenceDeg) {
  // Planes through 1 m at the principal point (7, 7) of a 16 x 16 image, tilted 70, 82 and 87
  // deg; the principal point is pixel 7 * 16 + 7 = 119, its normal draw the 119th of the
  // frame's counter-based stream. Beyond the 80 deg cap both steep planes get exactly
  // sigma(1 m, 80 deg) = 7.70 mm; the 70 deg plane sigma(1 m, 70 deg) = 2.53 mm.
  const core::CameraIntrinsics k = SmallCamera(16);
  constexpr std::uint64_t kSeed = 5;
  const double n = NthNormal(kSeed, 7 * 16 + 7);
  ASSERT_GT(std::abs(n), 0.5) << "pick a seed whose draw separates the sigmas";
  const auto centre_mm = [&](double theta_deg, double cap_deg) {
    const auto depth = Plane(k, 1.0, theta_deg * kDeg);
    for (const float z : depth) EXPECT_TRUE(z >= 0.5f && z <= 4.5f) << theta_deg;  // all valid
    EXPECT_EQ(depth[7 * 16 + 7], 1.0f);
    DepthNoiseConfig config = AxialNoiseOnly();
    config.max_incidence_deg = cap_deg;
    FrameDraws rng(kSeed);
    core::DepthImage image;
    MakeKinectDepth(depth, PixelRays::Of(k), config, rng.Next(), image);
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
  FrameDraws rng(9);
  core::DepthImage image;
  // A pixel at 0.6 m next to one at 4.4 m (everything else empty, one vertical neighbour at
  // 0.6 m): an incidence near 90 deg, capped at 89 deg, sigma(0.6 m, 89 deg) = 370 mm. A
  // draw below -1.62 (5.3 %) would give < 0.5 mm: the output is then 1 mm, never 0 ("no
  // return"). 400 frames: 21 such expected, P(none) = 1e-9.
  std::vector<float> steep(256, 0.0f);
  steep[7 * 16 + 7] = 0.6f;
  steep[7 * 16 + 8] = 4.4f;
  steep[8 * 16 + 7] = 0.6f;
  DepthNoiseConfig config = AxialNoiseOnly();
  config.max_incidence_deg = 89.0;
  int clamped_low = 0;
  for (int frame = 0; frame < 400; ++frame) {
    MakeKinectDepth(steep, PixelRays::Of(k), config, rng.Next(), image);
    ASSERT_EQ(image.depth_mm.size(), 256u);
    EXPECT_GE(image.At(7, 7), 1);
    clamped_low += image.At(7, 7) == 1;
  }
  EXPECT_GT(clamped_low, 0);
  // A frontal plane at 64.9 m (range up to 64.99 m): sigma 1233 mm, so 30 % of the draws
  // exceed 65535 mm; they are clamped to 65535, never wrapped to small values: all outputs
  // within 6 sigma below (57500) and at most 65535.
  DepthNoiseConfig far = AxialNoiseOnly();
  far.max_range_m = 64.99;
  MakeKinectDepth(std::vector<float>(256, 64.9f), PixelRays::Of(k), far, rng.Next(), image);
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
  FrameDraws r1(99), r2(99), r3(100);
  MakeKinectDepth(depth, PixelRays::Of(k), AxialNoiseOnly(), r1.Next(), a);
  MakeKinectDepth(depth, PixelRays::Of(k), AxialNoiseOnly(), r2.Next(), b);
  MakeKinectDepth(depth, PixelRays::Of(k), AxialNoiseOnly(), r3.Next(), c);
  EXPECT_EQ(a.depth_mm, b.depth_mm);
  EXPECT_NE(a.depth_mm, c.depth_mm);
}

TEST(DepthNoiseTest, RejectsBadInput) {
  const core::CameraIntrinsics k = SmallCamera(4);
  FrameDraws rng(1);
  core::DepthImage image;
  EXPECT_THROW(MakeKinectDepth(std::vector<float>(15, 1.0f), PixelRays::Of(k), AxialNoiseOnly(), rng.Next(), image),
               std::invalid_argument);
  DepthNoiseConfig bad = AxialNoiseOnly();
  bad.max_range_m = 0.1;
  EXPECT_THROW(MakeKinectDepth(std::vector<float>(16, 1.0f), PixelRays::Of(k), bad, rng.Next(), image),
               std::invalid_argument);
}

// The depth noise's configuration problems: the cap within the model's own clamp (89.9 deg),
// ranges that fit uint16 millimetres.
TEST(DepthNoiseTest, ConfigProblemsNameTheField) {
  DepthNoiseConfig config = AxialNoiseOnly();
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

// Through the factory lens, every pixel's ray is its undistorted normalized coordinates (the
// distortion maps it back onto the pixel to 1e-6 px), and the incidence of a tilted plane is
// right at the corners too (pinhole rays were up to 2.5 deg off there).
TEST(DepthNoiseTest, RaysThroughTheLensAndIncidenceAtTheCorners) {
  const core::CameraIntrinsics lens;  // the factory lens, 512 x 424
  ASSERT_TRUE(lens.HasDistortion());
  const PixelRays rays = PixelRays::Of(lens);
  ASSERT_EQ(rays.x_over_z.size(), 512u * 424u);
  double worst_px = 0.0;
  for (std::size_t i = 0; i < rays.x_over_z.size(); i += 97) {
    core::Vec3 p_C{rays.x_over_z[i], rays.y_over_z[i], 1.0};
    double u = 0.0, v = 0.0;
    core::ProjectToPixel(lens, p_C, u, v);
    worst_px = std::max({worst_px, std::abs(u - static_cast<double>(i % 512)),
                         std::abs(v - static_cast<double>(i / 512))});
  }
  EXPECT_LT(worst_px, 1e-6);
  // A plane through (0, 0, 2 m) tilted 45 deg about the vertical axis, seen through the lens:
  // along pixel ray r, z = (n . p0) / (n . r) (up to 8 m at the right-hand corners).
  const double theta = 45.0 * kDeg;
  std::vector<float> depth(rays.x_over_z.size());
  for (std::size_t i = 0; i < depth.size(); ++i) {
    depth[i] = static_cast<float>(-std::cos(theta) * 2.0 /
                                  (std::sin(theta) * rays.x_over_z[i] - std::cos(theta)));
  }
  for (const auto& [u, v] : {std::pair{0, 0}, std::pair{511, 0}, std::pair{0, 423},
                             std::pair{511, 423}, std::pair{256, 212}}) {
    EXPECT_NEAR(EstimateIncidenceRad(depth, rays, u, v) / kDeg, 45.0, 0.05) << u << "," << v;
  }
}

// A frontal step: columns 0-9 at 2 m, 10-19 at 3 m (20 x 20 pixels, no noise, no filter).
std::vector<float> Step(const core::CameraIntrinsics& k, double near_m, double far_m) {
  std::vector<float> depth;
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      depth.push_back(static_cast<float>(u < k.width_px / 2 ? near_m : far_m));
    }
  }
  return depth;
}

// The other surface's share s of a flying pixel of depth z between its own z_self and the
// other surface's z_other: the inverse of the header's mixing formula.
double OtherShare(double z, double z_self, double z_other) {
  // z = ((1 - s) / z_s + s / z_o) / ((1 - s) / z_s^2 + s / z_o^2), solved for s.
  const double a = 1.0 / z_self - z / (z_self * z_self);
  const double b = 1.0 / z_other - z / (z_other * z_other);
  return a / (a - b);
}

// Flying pixels: only the two columns beside the edge change, each toward the other surface,
// with a share uniform in [0, max_other_share): mean 0.25, sd 0.144 for the default 0.5; over
// 2 x 20 x 100 = 4000 pixels the mean is within 0.01 (7 standard errors) and every share is
// inside [0, 0.5]. Everything else is exact.
TEST(DepthNoiseTest, FlyingPixelsMixTheTwoSurfacesBesideAnEdge) {
  const core::CameraIntrinsics k = SmallCamera(20);
  const auto depth = Step(k, 2.0, 3.0);
  DepthNoiseConfig config = AxialNoiseOnly();
  config.enabled = false;
  config.flying_pixels.enabled = true;
  const PixelRays rays = PixelRays::Of(k);
  FrameDraws rng(3);
  core::DepthImage image;
  double share_sum = 0.0;
  int shares = 0;
  int moved_near = 0, moved_far = 0;
  for (int frame = 0; frame < 100; ++frame) {
    MakeKinectDepth(depth, rays, config, rng.Next(), image);
    for (int v = 0; v < 20; ++v) {
      for (int u = 0; u < 20; ++u) {
        const double mm = image.At(u, v);
        if (u != 9 && u != 10) {
          ASSERT_EQ(mm, u < 10 ? 2000.0 : 3000.0) << u << "," << v;
          continue;
        }
        const double z_self = u == 9 ? 2.0 : 3.0;
        const double z_other = u == 9 ? 3.0 : 2.0;
        // Whole millimetres: the share recovered to about 1e-3.
        const double s = OtherShare(mm * 1e-3, z_self, z_other);
        ASSERT_GE(s, -0.01) << mm;
        ASSERT_LE(s, 0.51) << mm;
        share_sum += s;
        ++shares;
        if (u == 9 && mm > 2000.0) ++moved_near;
        if (u == 10 && mm < 3000.0) ++moved_far;
      }
    }
  }
  EXPECT_NEAR(share_sum / shares, 0.25, 0.01);
  // Nearly every edge pixel moves by a millimetre or more (a share above about 0.001).
  EXPECT_GT(moved_near, 1800);
  EXPECT_GT(moved_far, 1900);
  // A step under edge_jump_mm is no edge.
  config.flying_pixels.edge_jump_mm = 1500.0;
  MakeKinectDepth(depth, rays, config, rng.Next(), image);
  EXPECT_EQ(image.At(9, 5), 2000);
  EXPECT_EQ(image.At(10, 5), 3000);
}

// libfreenect2's rule, written out plainly for every interior pixel (the reference the fast
// candidate search is compared with).
std::vector<std::uint16_t> ReferenceFilter(const EdgeFilterConfig& c, const core::DepthImage& in) {
  std::vector<std::uint16_t> out = in.depth_mm;
  for (int v = 1; v + 1 < in.height_px; ++v) {
    for (int u = 1; u + 1 < in.width_px; ++u) {
      const double d = in.At(u, v);
      if (d == 0.0) continue;
      double lo = d, hi = d, ab_sum = 0.0, ab_sq = 0.0;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const double n = in.At(u + du, v + dv);
          const double ab = n > 0.0 ? c.ab_sum_at_1m * 1e6 / (n * n) : 0.0;
          ab_sum += ab;
          ab_sq += ab * ab;
          if (n > 0.0) {
            lo = std::min(lo, n);
            hi = std::max(hi, n);
          }
        }
      }
      const double sd = std::sqrt(std::max(9.0 * ab_sq - ab_sum * ab_sum, 0.0)) / 9.0;
      const double a = std::abs(d - lo), b = std::abs(d - hi);
      if (sd / std::max(ab_sum / 9.0, c.ab_avg_min) >= c.ab_std_dev_threshold &&
          a > c.close_delta_mm && b > c.far_delta_mm && std::max(a, b) > c.max_delta_mm &&
          0.5 * (a + b) > c.avg_delta_mm) {
        out[static_cast<std::size_t>(v * in.width_px + u)] = 0;
      }
    }
  }
  return out;
}

// The rule's thresholds, pixel by pixel: a pixel between a near and a far neighbour goes; one
// within 50 mm of the nearest, or within 30 mm of the farthest, or in a neighbourhood spanning
// 100 mm or less, stays; the border stays.
TEST(DepthNoiseTest, EdgeFilterFollowsLibfreenect2sRule) {
  core::DepthImage image;
  image.width_px = 5;
  image.height_px = 3;
  // Row 1's centre (2, 1) is the pixel under test; its neighbours are 2000 (left) and 3000
  // (right) columns.
  auto centre_after = [&](std::uint16_t left, std::uint16_t centre, std::uint16_t right) {
    image.depth_mm = {left, left, centre, right, right, left, left, centre, right, right,
                      left, left, centre, right, right};
    FilterEdgePixels(EdgeFilterConfig{}, image);
    return image.At(2, 1);
  };
  EXPECT_EQ(centre_after(2000, 2500, 3000), 0);       // between: gone
  EXPECT_EQ(centre_after(2000, 2050, 3000), 2050);    // |d - min| = 50, not more: stays
  EXPECT_EQ(centre_after(2000, 2051, 3000), 0);
  EXPECT_EQ(centre_after(2000, 2970, 3000), 2970);    // |d - max| = 30: stays
  EXPECT_EQ(centre_after(2000, 2969, 3000), 0);
  EXPECT_EQ(centre_after(2000, 2060, 2100), 2060);    // spans 100 mm: stays
  EXPECT_EQ(centre_after(2000, 2060, 2102), 2060);    // |d - max| 42, |d - min| 60 < 100
  EXPECT_EQ(centre_after(2000, 2060, 2200), 0);       // 140 > 100
  EXPECT_EQ(centre_after(2000, 2500, 0), 2500);       // no far neighbour with depth
  EXPECT_EQ(image.At(0, 1), 2000);                    // the border passes
  // The amplitude test: with amplitudes below ab_avg_min the spread counts against 50, and a
  // small one does not reach 0.05.
  EdgeFilterConfig dim;
  dim.ab_sum_at_1m = 1.0;  // 1/4 .. 1/9 at 2-3 m: sd / 50 << 0.05
  image.depth_mm = {2000, 2000, 2500, 3000, 3000, 2000, 2000, 2500, 3000, 3000,
                    2000, 2000, 2500, 3000, 3000};
  FilterEdgePixels(dim, image);
  EXPECT_EQ(image.At(2, 1), 2500);
}

// On random images with edges, the fast filter equals the plain rule pixel for pixel.
TEST(DepthNoiseTest, EdgeFilterEqualsThePlainRuleOnRandomImages) {
  core::Rng rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    core::DepthImage image;
    image.width_px = 40;
    image.height_px = 30;
    // Blocks of random depth (edges everywhere), a few holes, small noise.
    for (int v = 0; v < 30; ++v) {
      for (int u = 0; u < 40; ++u) {
        const std::uint64_t block = static_cast<std::uint64_t>((u / 4) * 31 + (v / 3) * 17 + trial);
        core::Rng block_rng(block);
        double mm = block_rng.Uniform(600.0, 4400.0) + rng.Normal(0.0, 20.0);
        if (rng.Uniform01() < 0.05) mm = 0.0;
        if (rng.Uniform01() < 0.1) mm = rng.Uniform(600.0, 4400.0);  // flying pixels
        image.depth_mm.push_back(static_cast<std::uint16_t>(mm));
      }
    }
    const auto expected = ReferenceFilter(EdgeFilterConfig{}, image);
    FilterEdgePixels(EdgeFilterConfig{}, image);
    ASSERT_EQ(image.depth_mm, expected) << "trial " << trial;
  }
}

// The whole pipeline at a 2 m / 3 m step with the defaults: without the filter many pixels
// beside the edge float more than 100 mm from both surfaces; the filter removes most of them.
// Not all: a floating pixel whose neighbours on the other side float too can be within 50 mm
// of the nearest of them (measured: 142 of 1483 survive, 9.6 %; the bound is 20 %).
TEST(DepthNoiseTest, TheFilterRemovesThePixelsFloatingBetweenTheSurfaces) {
  const core::CameraIntrinsics k = SmallCamera(20);
  const auto depth = Step(k, 2.0, 3.0);
  const PixelRays rays = PixelRays::Of(k);
  auto floating = [&](const DepthNoiseConfig& config) {
    FrameDraws rng(5);
    core::DepthImage image;
    int count = 0;
    for (int frame = 0; frame < 50; ++frame) {
      MakeKinectDepth(depth, rays, config, rng.Next(), image);
      for (const std::uint16_t mm : image.depth_mm) {
        if (mm > 2100 && mm < 2900) ++count;
      }
    }
    return count;
  };
  DepthNoiseConfig unfiltered;
  unfiltered.edge_filter.enabled = false;
  // Of 2 x 20 x 50 = 2000 edge pixels: a share above 0.047 moves a far-side pixel more than
  // 100 mm (about 90 % of them), above 0.2 a near-side one (about 60 %): 1483 measured.
  const int without_filter = floating(unfiltered);
  EXPECT_GT(without_filter, 1200);
  EXPECT_LT(floating(DepthNoiseConfig{}), 0.2 * without_filter);
}

// Windows (at the border, overlapping, inside) get exactly the whole image's values, with every
// effect on; the rest is 0; no window gives an empty image.
TEST(DepthNoiseTest, WindowsGetTheWholeImagesValues) {
  const core::CameraIntrinsics k = SmallCamera(20);
  const auto depth = Step(k, 2.0, 3.0);
  const PixelRays rays = PixelRays::Of(k);
  const core::CounterRng draws = core::CounterRng(3, "test").ForItem(1);
  core::DepthImage whole, part;
  MakeKinectDepth(depth, rays, DepthNoiseConfig{}, draws, whole);
  const std::vector<core::PixelRect> windows = {
      {-3, -3, 4, 4}, {8, 2, 12, 9}, {10, 6, 15, 12}, {18, 15, 25, 25}};
  MakeKinectDepthIn(windows, depth, rays, DepthNoiseConfig{}, draws, part);
  ASSERT_EQ(part.depth_mm.size(), whole.depth_mm.size());
  ASSERT_EQ(part.windows.size(), 4u);
  EXPECT_EQ(part.windows[0].u0, 0);   // cut to the image
  EXPECT_EQ(part.windows[3].u1, 19);
  int edge_pixels_changed = 0;
  for (int v = 0; v < 20; ++v) {
    for (int u = 0; u < 20; ++u) {
      const bool inside = std::any_of(windows.begin(), windows.end(),
                                      [&](const core::PixelRect& w) { return w.Contains(u, v); });
      ASSERT_EQ(part.At(u, v), inside ? whole.At(u, v) : 0) << u << "," << v;
      edge_pixels_changed += inside && (u == 9 || u == 10) && whole.At(u, v) != 2000 &&
                             whole.At(u, v) != 3000;
    }
  }
  EXPECT_GT(edge_pixels_changed, 0);  // the windows hold flying or filtered pixels
  MakeKinectDepthIn({}, depth, rays, DepthNoiseConfig{}, draws, part);
  EXPECT_EQ(part.width_px, 0);
  EXPECT_TRUE(part.depth_mm.empty());
  MakeKinectDepthIn({{30, 30, 40, 40}}, depth, rays, DepthNoiseConfig{}, draws, part);
  EXPECT_TRUE(part.depth_mm.empty());  // off the image
}

// The flying pixels' and the filter's problems are named under their section.
TEST(DepthNoiseTest, EdgeConfigProblemsNameTheirSection) {
  DepthNoiseConfig config;
  EXPECT_TRUE(config.Problems().empty());
  config.flying_pixels.max_other_share = 1.5;
  config.edge_filter.far_delta_mm = -1.0;
  const auto problems = config.Problems();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_EQ(problems[0].field, "flying_pixels.max_other_share");
  EXPECT_EQ(problems[1].field, "edge_filter.far_delta_mm");
}

}  // namespace
}  // namespace trigait::sim
