#include "sim/depth_noise.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace trigait::sim {

core::ConfigProblems DepthNoiseConfig::Problems() const {
  // Depths must fit uint16 millimetres (65.535 m).
  core::ConfigCheck check;
  check.Range("max_incidence_deg", max_incidence_deg, 0.0, 89.9)
      .Range("min_range_m", min_range_m, 0.01, 65.0)
      .Range("max_range_m", max_range_m, 0.01, 65.0)
      .Require(max_range_m > min_range_m, "max_range_m", "must be larger than min_range_m");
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

// The ray of each pixel column and row: a pixel's 3D point at depth z is z (x_over_z[u],
// y_over_z[v], 1). Tabulated once per image.
struct PixelRays {
  std::vector<double> x_over_z;
  std::vector<double> y_over_z;
  explicit PixelRays(const core::CameraIntrinsics& k) {
    x_over_z.resize(static_cast<std::size_t>(std::max(k.width_px, 0)));
    y_over_z.resize(static_cast<std::size_t>(std::max(k.height_px, 0)));
    for (std::size_t u = 0; u < x_over_z.size(); ++u) {
      x_over_z[u] = (static_cast<double>(u) - k.cx_px) / k.fx_px;
    }
    for (std::size_t v = 0; v < y_over_z.size(); ++v) {
      y_over_z[v] = (static_cast<double>(v) - k.cy_px) / k.fy_px;
    }
  }
};

// acos(x) for x in [0, 1] to within 5e-5 rad (Abramowitz & Stegun 4.4.45): a sixth of a
// paper_walk run was std::acos (perf); the noise model needs the angle to a degree at best.
inline double FastAcos01(double x) {
  return std::sqrt(1.0 - x) * (1.5707288 + x * (-0.2121144 + x * (0.0742610 - 0.0187293 * x)));
}

// The incidence angle at (u, v): see EstimateIncidenceRad. Depths of 0 (no surface) and pixels
// outside the image are missing neighbours.
inline double IncidenceRad(const float* depth_m, int w, int h, const PixelRays& rays, int u,
                           int v) {
  const std::size_t index =
      static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
  const double z = depth_m[index];
  if (!(z > 0.0)) return 0.0;
  const double x_over_z = rays.x_over_z[static_cast<std::size_t>(u)];
  const double y_over_z = rays.y_over_z[static_cast<std::size_t>(v)];
  // The neighbours' depths (0 when missing).
  const double z_right = u + 1 < w ? depth_m[index + 1] : 0.0;
  const double z_left = u > 0 ? depth_m[index - 1] : 0.0;
  const double z_down = v + 1 < h ? depth_m[index + static_cast<std::size_t>(w)] : 0.0;
  const double z_up = v > 0 ? depth_m[index - static_cast<std::size_t>(w)] : 0.0;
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
  if (!pick(z_right, z_left, right) || !pick(z_down, z_up, down)) return 0.0;
  double tu[3], tv[3];
  if (right) {
    const double x_next = rays.x_over_z[static_cast<std::size_t>(u + 1)];
    tu[0] = z_right * x_next - z * x_over_z;
    tu[1] = (z_right - z) * y_over_z;
    tu[2] = z_right - z;
  } else {
    const double x_prev = rays.x_over_z[static_cast<std::size_t>(u - 1)];
    tu[0] = z * x_over_z - z_left * x_prev;
    tu[1] = (z - z_left) * y_over_z;
    tu[2] = z - z_left;
  }
  if (down) {
    const double y_next = rays.y_over_z[static_cast<std::size_t>(v + 1)];
    tv[0] = (z_down - z) * x_over_z;
    tv[1] = z_down * y_next - z * y_over_z;
    tv[2] = z_down - z;
  } else {
    const double y_prev = rays.y_over_z[static_cast<std::size_t>(v - 1)];
    tv[0] = (z - z_up) * x_over_z;
    tv[1] = z * y_over_z - z_up * y_prev;
    tv[2] = z - z_up;
  }
  // The normal n = tu x tv; the angle between it and the optical axis.
  const double n[3] = {tu[1] * tv[2] - tu[2] * tv[1], tu[2] * tv[0] - tu[0] * tv[2],
                       tu[0] * tv[1] - tu[1] * tv[0]};
  const double norm = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (!(norm > 0.0)) return 0.0;
  return FastAcos01(std::min(std::abs(n[2]) / norm, 1.0));
}

}  // namespace

double EstimateIncidenceRad(const std::vector<float>& depth_m, const core::CameraIntrinsics& k,
                            int u, int v) {
  const std::size_t count = static_cast<std::size_t>(std::max(k.width_px, 0)) *
                            static_cast<std::size_t>(std::max(k.height_px, 0));
  if (depth_m.size() != count || u < 0 || v < 0 || u >= k.width_px || v >= k.height_px) return 0.0;
  return IncidenceRad(depth_m.data(), k.width_px, k.height_px, PixelRays(k), u, v);
}

void MakeKinectDepth(const std::vector<float>& depth_m, const core::CameraIntrinsics& k,
                     const DepthNoiseConfig& config, core::Rng& rng, core::DepthImage& out) {
  const std::size_t count = static_cast<std::size_t>(std::max(k.width_px, 0)) *
                            static_cast<std::size_t>(std::max(k.height_px, 0));
  if (depth_m.size() != count || count == 0) {
    throw std::invalid_argument("depth image has " + std::to_string(depth_m.size()) +
                                " pixels, the intrinsics " + std::to_string(k.width_px) + "x" +
                                std::to_string(k.height_px));
  }
  core::ThrowIfInvalid("depth noise", config.Problems());
  out.width_px = k.width_px;
  out.height_px = k.height_px;
  out.depth_mm.resize(count);
  const double max_theta = config.max_incidence_deg * std::numbers::pi / 180.0;
  const PixelRays rays(k);

  // Rows [row_begin, row_end) with their own random stream.
  auto convert_rows = [&](int row_begin, int row_end, core::Rng& row_rng) {
    for (int v = row_begin; v < row_end; ++v) {
      std::size_t index = static_cast<std::size_t>(v) * static_cast<std::size_t>(k.width_px);
      for (int u = 0; u < k.width_px; ++u, ++index) {
        const double z = depth_m[index];
        // Validity on the true depth.
        if (!(z >= config.min_range_m && z <= config.max_range_m)) {
          out.depth_mm[index] = 0;
          continue;
        }
        double mm = 1000.0 * z;
        if (config.enabled) {
          const double theta = std::min(
              IncidenceRad(depth_m.data(), k.width_px, k.height_px, rays, u, v), max_theta);
          mm += AxialNoiseSigmaMm(z, theta) * row_rng.Normal01();
        }
        // Round half up, at least 1 mm (0 means "no return"): truncating the clamped positive
        // value is floor(mm + 0.5), without floor's cost.
        out.depth_mm[index] = static_cast<std::uint16_t>(std::clamp(mm + 0.5, 1.0, 65535.0));
      }
    }
  };

  // (Two threads for the two halves of the image measured slower here: 4.05x against 4.4x
  // real time for paper_walk on the 2-core machine.)
  convert_rows(0, k.height_px, rng);
}

}  // namespace trigait::sim
