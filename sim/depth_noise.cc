#include "sim/depth_noise.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace trigait::sim {

double AxialNoiseSigmaMm(double z_m, double theta_rad) {
  constexpr double kMaxTheta = 89.9 * std::numbers::pi / 180.0;
  const double theta = std::clamp(theta_rad, 0.0, kMaxTheta);
  const double rest = 0.5 * std::numbers::pi - theta;
  return 1.5 - 0.5 * z_m + 0.3 * z_m * z_m +
         0.1 * std::pow(z_m, 1.5) * theta * theta / (rest * rest);
}

double EstimateIncidenceRad(const std::vector<float>& depth_m, const core::CameraIntrinsics& k,
                            int u, int v) {
  const int w = k.width_px;
  const int h = k.height_px;
  auto z_at = [&](int uu, int vv) -> double {
    if (uu < 0 || uu >= w || vv < 0 || vv >= h) return 0.0;
    return depth_m[static_cast<std::size_t>(vv) * static_cast<std::size_t>(w) +
                   static_cast<std::size_t>(uu)];
  };
  const double z = z_at(u, v);
  if (!(z > 0.0)) return 0.0;
  // The 3D point of pixel (uu, vv) at depth zz, camera frame.
  auto point = [&](int uu, int vv, double zz, double p[3]) {
    p[0] = zz * (uu - k.cx_px) / k.fx_px;
    p[1] = zz * (vv - k.cy_px) / k.fy_px;
    p[2] = zz;
  };
  double centre[3];
  point(u, v, z, centre);
  // A tangent toward the neighbour (on either side) with the smaller depth step.
  auto tangent = [&](int du, int dv, double t[3]) {
    const double z_plus = z_at(u + du, v + dv);
    const double z_minus = z_at(u - du, v - dv);
    const bool plus_ok = z_plus > 0.0;
    const bool minus_ok = z_minus > 0.0;
    if (!plus_ok && !minus_ok) return false;
    const bool use_plus = plus_ok && (!minus_ok || std::abs(z_plus - z) <= std::abs(z_minus - z));
    double p[3];
    if (use_plus) {
      point(u + du, v + dv, z_plus, p);
      for (int i = 0; i < 3; ++i) t[i] = p[i] - centre[i];
    } else {
      point(u - du, v - dv, z_minus, p);
      for (int i = 0; i < 3; ++i) t[i] = centre[i] - p[i];
    }
    return true;
  };
  double tu[3], tv[3];
  if (!tangent(1, 0, tu) || !tangent(0, 1, tv)) return 0.0;
  const double n[3] = {tu[1] * tv[2] - tu[2] * tv[1], tu[2] * tv[0] - tu[0] * tv[2],
                       tu[0] * tv[1] - tu[1] * tv[0]};
  const double norm = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (!(norm > 0.0)) return 0.0;
  return std::acos(std::clamp(std::abs(n[2]) / norm, 0.0, 1.0));
}

void MakeKinectDepth(const std::vector<float>& depth_m, const core::CameraIntrinsics& k,
                     const DepthNoiseConfig& config, core::Rng& rng, core::DepthImage& out) {
  const std::size_t count =
      static_cast<std::size_t>(std::max(k.width_px, 0)) * static_cast<std::size_t>(std::max(k.height_px, 0));
  if (depth_m.size() != count || count == 0) {
    throw std::invalid_argument("depth image has " + std::to_string(depth_m.size()) +
                                " pixels, the intrinsics " + std::to_string(k.width_px) + "x" +
                                std::to_string(k.height_px));
  }
  if (!(config.min_range_m > 0.0 && config.max_range_m > config.min_range_m &&
        config.max_range_m < 65.0 && config.max_incidence_deg >= 0.0 &&
        config.max_incidence_deg < 90.0)) {
    throw std::invalid_argument("depth noise config: need 0 < min_range < max_range < 65 m and "
                                "0 <= max_incidence_deg < 90");
  }
  out.width_px = k.width_px;
  out.height_px = k.height_px;
  out.depth_mm.resize(count);
  const double max_theta = config.max_incidence_deg * std::numbers::pi / 180.0;
  std::size_t index = 0;
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u, ++index) {
      const double z = depth_m[index];
      // Validity on the true depth.
      if (!(z >= config.min_range_m && z <= config.max_range_m)) {
        out.depth_mm[index] = 0;
        continue;
      }
      double mm = 1000.0 * z;
      if (config.enabled) {
        const double theta = std::min(EstimateIncidenceRad(depth_m, k, u, v), max_theta);
        mm += AxialNoiseSigmaMm(z, theta) * rng.Normal01();
      }
      out.depth_mm[index] = static_cast<std::uint16_t>(std::clamp(std::lround(mm), 1L, 65535L));
    }
  }
}

}  // namespace trigait::sim
