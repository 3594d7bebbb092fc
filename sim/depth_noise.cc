#include "sim/depth_noise.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace trigait::sim {

core::ConfigProblems FlyingPixelConfig::Problems() const {
  core::ConfigCheck check;
  check.Range("edge_jump_mm", edge_jump_mm, 1.0, 10000.0)
      .Range("max_other_share", max_other_share, 0.0, 1.0);
  return check.problems();
}

core::ConfigProblems EdgeFilterConfig::Problems() const {
  core::ConfigCheck check;
  check.Range("close_delta_mm", close_delta_mm, 0.0, 10000.0)
      .Range("far_delta_mm", far_delta_mm, 0.0, 10000.0)
      .Range("max_delta_mm", max_delta_mm, 0.0, 10000.0)
      .Range("avg_delta_mm", avg_delta_mm, 0.0, 10000.0)
      .Range("ab_std_dev_threshold", ab_std_dev_threshold, 0.0, 10.0)
      .Range("ab_avg_min", ab_avg_min, 0.0, 1e6)
      .Range("ab_sum_at_1m", ab_sum_at_1m, 0.0, 1e6);
  return check.problems();
}

core::ConfigProblems DepthNoiseConfig::Problems() const {
  // Depths must fit uint16 millimetres (65.535 m).
  core::ConfigCheck check;
  check.Range("max_incidence_deg", max_incidence_deg, 0.0, 89.9)
      .Range("min_range_m", min_range_m, 0.01, 65.0)
      .Range("max_range_m", max_range_m, 0.01, 65.0)
      .Require(max_range_m > min_range_m, "max_range_m", "must be larger than min_range_m")
      .Nested("flying_pixels", flying_pixels.Problems())
      .Nested("edge_filter", edge_filter.Problems())
      .Nested("multipath", multipath.Problems())
      .Nested("interference", interference.Problems());
  return check.problems();
}

double AxialNoiseSigmaMm(double z_m, double theta_rad) {
  constexpr double kMaxTheta = 89.9 * std::numbers::pi / 180.0;
  const double theta = std::clamp(theta_rad, 0.0, kMaxTheta);
  const double rest = 0.5 * std::numbers::pi - theta;
  // z^1.5 as z sqrt(z): pow() was a tenth of a whole run's instructions (callgrind).
  return 1.5 - 0.5 * z_m + 0.3 * z_m * z_m +
         0.1 * z_m * std::sqrt(z_m) * theta * theta / (rest * rest);
}

namespace {

// acos(x) for x in [0, 1] to within 5e-5 rad (Abramowitz & Stegun 4.4.45): a sixth of a
// paper_walk run was std::acos (perf); the noise model needs the angle to a degree at best.
inline double FastAcos01(double x) {
  return std::sqrt(1.0 - x) * (1.5707288 + x * (-0.2121144 + x * (0.0742610 - 0.0187293 * x)));
}

// The true depths of a pixel's four neighbours (0 where missing or outside the image).
struct Neighbours {
  double right = 0.0, left = 0.0, down = 0.0, up = 0.0;
  Neighbours(const float* depth_m, int w, int h, std::size_t index, int u, int v) {
    const auto row = static_cast<std::size_t>(w);
    if (u + 1 < w) right = depth_m[index + 1];
    if (u > 0) left = depth_m[index - 1];
    if (v + 1 < h) down = depth_m[index + row];
    if (v > 0) up = depth_m[index - row];
  }
};

// The incidence angle at pixel `index` = (u, v) of true depth z > 0: see EstimateIncidenceRad.
// Depths of 0 (no surface) and pixels outside the image are missing neighbours.
inline double IncidenceRad(const PixelRays& rays, const Neighbours& n, double z,
                           std::size_t index) {
  const auto row = static_cast<std::size_t>(rays.width_px);
  const double* x = rays.x_over_z.data();
  const double* y = rays.y_over_z.data();
  // A tangent toward the neighbour (on either side) with the smaller depth step: the
  // difference of the 3D points z (x_over_z, y_over_z, 1), taken in the +u (+v) direction.
  auto pick = [z](double z_plus, double z_minus, bool& use_plus) {
    const bool plus_ok = z_plus > 0.0;
    const bool minus_ok = z_minus > 0.0;
    if (!plus_ok && !minus_ok) return false;
    use_plus = plus_ok && (!minus_ok || std::abs(z_plus - z) <= std::abs(z_minus - z));
    return true;
  };
  bool right = false, down = false;
  if (!pick(n.right, n.left, right) || !pick(n.down, n.up, down)) return 0.0;
  // tangent = P(plus side) - P(minus side), P(i) = z_i (x_i, y_i, 1).
  auto tangent = [&](double z_a, std::size_t a, double z_b, std::size_t b, double* t) {
    t[0] = z_a * x[a] - z_b * x[b];
    t[1] = z_a * y[a] - z_b * y[b];
    t[2] = z_a - z_b;
  };
  double tu[3], tv[3];
  if (right) {
    tangent(n.right, index + 1, z, index, tu);
  } else {
    tangent(z, index, n.left, index - 1, tu);
  }
  if (down) {
    tangent(n.down, index + row, z, index, tv);
  } else {
    tangent(z, index, n.up, index - row, tv);
  }
  // The normal n = tu x tv; the angle between it and the optical axis.
  const double normal[3] = {tu[1] * tv[2] - tu[2] * tv[1], tu[2] * tv[0] - tu[0] * tv[2],
                            tu[0] * tv[1] - tu[1] * tv[0]};
  const double norm =
      std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  if (!(norm > 0.0)) return 0.0;
  return FastAcos01(std::min(std::abs(normal[2]) / norm, 1.0));
}

// Step 1: the depth a pixel of true depth z > 0 reports when its footprint straddles an edge
// (the formula in the header); z itself away from edges. `uniform` in (0, 1) is the pixel's
// draw of its share.
inline double SeenDepth(const FlyingPixelConfig& flying, const Neighbours& n, double z,
                        double uniform) {
  // The steps to the neighbours with a surface (branch-free: most pixels are no edge).
  const double step_right = n.right > 0.0 ? std::abs(n.right - z) : 0.0;
  const double step_left = n.left > 0.0 ? std::abs(n.left - z) : 0.0;
  const double step_down = n.down > 0.0 ? std::abs(n.down - z) : 0.0;
  const double step_up = n.up > 0.0 ? std::abs(n.up - z) : 0.0;
  const double step = std::max(std::max(step_right, step_left), std::max(step_down, step_up));
  if (step <= flying.edge_jump_mm * 1e-3) return z;
  // The other surface: the neighbour with the largest step (the first of equals, in the
  // order right, left, down, up).
  const double other = step_right == step  ? n.right
                       : step_left == step ? n.left
                       : step_down == step ? n.down
                                           : n.up;
  const double share = flying.max_other_share * uniform;
  const double w_self = (1.0 - share) / (z * z);
  const double w_other = share / (other * other);
  return (w_self * z + w_other * other) / (w_self + w_other);
}

void CheckSize(std::size_t pixels, const PixelRays& rays) {
  const std::size_t count = static_cast<std::size_t>(std::max(rays.width_px, 0)) *
                            static_cast<std::size_t>(std::max(rays.height_px, 0));
  if (pixels != count || count == 0 || rays.x_over_z.size() != count ||
      rays.y_over_z.size() != count) {
    throw std::invalid_argument("depth image has " + std::to_string(pixels) +
                                " pixels, the camera " + std::to_string(rays.width_px) + "x" +
                                std::to_string(rays.height_px));
  }
}

}  // namespace

double EstimateIncidenceRad(const std::vector<float>& depth_m, const PixelRays& rays, int u,
                            int v) {
  const int w = rays.width_px;
  const int h = rays.height_px;
  const std::size_t count =
      static_cast<std::size_t>(std::max(w, 0)) * static_cast<std::size_t>(std::max(h, 0));
  if (depth_m.size() != count || rays.x_over_z.size() != count || u < 0 || v < 0 || u >= w ||
      v >= h) {
    return 0.0;
  }
  const std::size_t index =
      static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
  const double z = depth_m[index];
  if (!(z > 0.0)) return 0.0;
  return IncidenceRad(rays, Neighbours(depth_m.data(), w, h, index, u, v), z, index);
}

namespace {

// Steps 1 and 2 for the pixels of `region` (within the image), into `out` (sized already).
void SeenAndNoisy(const float* depth, const PixelRays& rays, const DepthNoiseConfig& config,
                  const core::CounterRng& draws, const core::PixelRect& region,
                  core::DepthImage& out) {
  const int w = rays.width_px;
  const int h = rays.height_px;
  const double max_theta = config.max_incidence_deg * std::numbers::pi / 180.0;
  for (int v = region.v0; v <= region.v1; ++v) {
    std::size_t index = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) +
                        static_cast<std::size_t>(region.u0);
    // Pixel i's draws: its normal (noise) and its uniform (flying share), a pair of pixels per
    // Philox call (CounterRng::DrawPair), made once for both.
    std::size_t pair_made = static_cast<std::size_t>(-1);
    std::array<core::CounterRng::NormalAndUniform, 2> pair{};
    for (int u = region.u0; u <= region.u1; ++u, ++index) {
      const double z_true = depth[index];
      if (!(z_true > 0.0)) {
        out.depth_mm[index] = 0;
        continue;
      }
      if (index / 2 != pair_made) {
        pair_made = index / 2;
        pair = draws.DrawPair(static_cast<std::uint32_t>(pair_made));
      }
      const core::CounterRng::NormalAndUniform& draw = pair[index % 2];
      const Neighbours neighbours(depth, w, h, index, u, v);
      const double z = config.flying_pixels.enabled
                           ? SeenDepth(config.flying_pixels, neighbours, z_true, draw.uniform)
                           : z_true;
      // Validity on the depth before noise.
      if (!(z >= config.min_range_m && z <= config.max_range_m)) {
        out.depth_mm[index] = 0;
        continue;
      }
      double mm = 1000.0 * z;
      if (config.enabled) {
        const double theta = std::min(IncidenceRad(rays, neighbours, z_true, index), max_theta);
        mm += AxialNoiseSigmaMm(z, theta) * draw.normal;
      }
      // Round half up, at least 1 mm (0 means "no return"): truncating the clamped positive
      // value is floor(mm + 0.5), without floor's cost.
      out.depth_mm[index] = static_cast<std::uint16_t>(std::clamp(mm + 0.5, 1.0, 65535.0));
    }
  }
}

}  // namespace

void MakeKinectDepth(const std::vector<float>& depth_m, const PixelRays& rays,
                     const DepthNoiseConfig& config, const core::CounterRng& draws,
                     core::DepthImage& out) {
  CheckSize(depth_m.size(), rays);
  core::ThrowIfInvalid("depth noise", config.Problems());
  out.width_px = rays.width_px;
  out.height_px = rays.height_px;
  out.depth_mm.resize(depth_m.size());
  out.windows.clear();
  SeenAndNoisy(depth_m.data(), rays, config, draws,
               core::PixelRect::Whole(rays.width_px, rays.height_px), out);
  if (config.edge_filter.enabled) FilterEdgePixels(config.edge_filter, out);
}

void MakeKinectDepthIn(const std::vector<core::PixelRect>& windows,
                       const std::vector<float>& depth_m, const PixelRays& rays,
                       const DepthNoiseConfig& config, const core::CounterRng& draws,
                       core::DepthImage& out) {
  CheckSize(depth_m.size(), rays);
  core::ThrowIfInvalid("depth noise", config.Problems());
  const int w = rays.width_px;
  const int h = rays.height_px;
  // The windows within the image; none: no image.
  std::vector<core::PixelRect> inside;
  for (const core::PixelRect& window : windows) {
    const core::PixelRect cut = window.Grown(0, w, h);
    if (!cut.Empty()) inside.push_back(cut);
  }
  out.windows = inside;
  if (inside.empty()) {
    out.width_px = out.height_px = 0;
    out.depth_mm.clear();
    return;
  }
  out.width_px = w;
  out.height_px = h;
  out.depth_mm.assign(depth_m.size(), 0);
  // The noisy depth of each window and the ring around it that the edge filter reads (a pixel
  // in two windows gets the same value twice), the filter's decisions on the windows alone,
  // then the ring cleared where no window holds it.
  for (const core::PixelRect& window : inside) {
    SeenAndNoisy(depth_m.data(), rays, config, draws, window.Grown(1, w, h), out);
  }
  if (config.edge_filter.enabled) FilterEdgePixels(config.edge_filter, out, inside);
  auto in_a_window = [&inside](int u, int v) {
    return std::any_of(inside.begin(), inside.end(),
                       [u, v](const core::PixelRect& window) { return window.Contains(u, v); });
  };
  for (const core::PixelRect& window : inside) {
    const core::PixelRect ring = window.Grown(1, w, h);
    for (int v = ring.v0; v <= ring.v1; ++v) {
      for (int u = ring.u0; u <= ring.u1; ++u) {
        if (window.Contains(u, v) || in_a_window(u, v)) continue;
        out.depth_mm[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) +
                     static_cast<std::size_t>(u)] = 0;
      }
    }
  }
}

void FilterEdgePixels(const EdgeFilterConfig& config, core::DepthImage& depth) {
  FilterEdgePixels(config, depth, {core::PixelRect::Whole(depth.width_px, depth.height_px)});
}

void FilterEdgePixels(const EdgeFilterConfig& config, core::DepthImage& depth,
                      const std::vector<core::PixelRect>& regions) {
  const int w = depth.width_px;
  const int h = depth.height_px;
  if (w < 3 || h < 3) return;  // every pixel on the border
  // The amplitude sum of a pixel of depth d mm: ab_sum_at_1m / z^2 (0 without depth).
  const double ab_scale = config.ab_sum_at_1m * 1e6;
  auto amplitude = [ab_scale](std::uint16_t d_mm) {
    return d_mm == 0 ? 0.0 : ab_scale / (static_cast<double>(d_mm) * d_mm);
  };
  const cv::Mat image(h, w, CV_16UC1, depth.depth_mm.data());
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  std::vector<std::size_t> dropped;
  for (const core::PixelRect& requested : regions) {
    // The decided pixels: the region less the image's border row and column.
    const core::PixelRect region = requested.Grown(0, w, h);
    const int u_first = std::max(region.u0, 1), u_last = std::min(region.u1, w - 2);
    const int v_first = std::max(region.v0, 1), v_last = std::min(region.v1, h - 2);
    if (u_first > u_last || v_first > v_last) continue;
    // The 3x3 maximum and the 3x3 minimum over pixels with depth (OpenCV's SIMD morphology) on
    // the region and its 1-pixel ring: only where they differ by more than max_delta_mm can
    // the rule trip (max(|d - min|, |d - max|) <= max - min), so the exact rule runs on those
    // few pixels alone.
    const core::PixelRect read = region.Grown(1, w, h);
    const cv::Rect roi(read.u0, read.v0, read.u1 - read.u0 + 1, read.v1 - read.v0 + 1);
    const cv::Mat window = image(roi);
    cv::Mat with_depth_or_top;
    window.copyTo(with_depth_or_top);
    with_depth_or_top.setTo(cv::Scalar(65535), window == 0);
    cv::Mat max3, min3;
    // BORDER_ISOLATED: the ring's own neighbours outside the ROI are not read (the ring's
    // results are not used).
    cv::dilate(window, max3, kernel, cv::Point(-1, -1), 1,
               cv::BORDER_CONSTANT | cv::BORDER_ISOLATED, cv::Scalar(0));
    cv::erode(with_depth_or_top, min3, kernel, cv::Point(-1, -1), 1,
              cv::BORDER_CONSTANT | cv::BORDER_ISOLATED, cv::Scalar(65535));
    for (int v = v_first; v <= v_last; ++v) {
      const std::uint16_t* row = image.ptr<std::uint16_t>(v);
      const std::uint16_t* row_max = max3.ptr<std::uint16_t>(v - read.v0);
      const std::uint16_t* row_min = min3.ptr<std::uint16_t>(v - read.v0);
      for (int u = u_first; u <= u_last; ++u) {
        const double d = row[u];
        const double local_max = row_max[u - read.u0];
        const double local_min = row_min[u - read.u0];
        if (d == 0.0 || local_max - local_min <= config.max_delta_mm) continue;
        // libfreenect2's rule on this pixel's neighbourhood.
        const double abs_min_diff = std::abs(d - local_min);
        const double abs_max_diff = std::abs(d - local_max);
        if (!(abs_min_diff > config.close_delta_mm && abs_max_diff > config.far_delta_mm &&
              std::max(abs_min_diff, abs_max_diff) > config.max_delta_mm &&
              0.5 * (abs_min_diff + abs_max_diff) > config.avg_delta_mm)) {
          continue;
        }
        double ab_sum = 0.0, ab_squared_sum = 0.0;
        for (int dv = -1; dv <= 1; ++dv) {
          const std::uint16_t* near_row = image.ptr<std::uint16_t>(v + dv);
          for (int du = -1; du <= 1; ++du) {
            const double ab = amplitude(near_row[u + du]);
            ab_sum += ab;
            ab_squared_sum += ab * ab;
          }
        }
        const double ab_sd = std::sqrt(std::max(9.0 * ab_squared_sum - ab_sum * ab_sum, 0.0)) / 9.0;
        if (ab_sd / std::max(ab_sum / 9.0, config.ab_avg_min) >= config.ab_std_dev_threshold) {
          dropped.push_back(static_cast<std::size_t>(v) * static_cast<std::size_t>(w) +
                            static_cast<std::size_t>(u));
        }
      }
    }
  }
  // Decided on the unfiltered image, as libfreenect2 does; then zeroed.
  for (const std::size_t i : dropped) depth.depth_mm[i] = 0;
}

}  // namespace trigait::sim
