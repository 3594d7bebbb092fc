#include "sim/depth_artifacts.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace trigait::sim {

core::ConfigProblems MultipathConfig::Problems() const {
  core::ConfigCheck check;
  check.Range("bias_mm", bias_mm, 0.0, 1000.0)
      .Range("radius_m", radius_m, 0.01, 2.0)
      .Range("height_m", height_m, 0.0, 2.0);
  return check.problems();
}

core::ConfigProblems InterferenceConfig::Problems() const {
  core::ConfigCheck check;
  check.Range("period_s", period_s, 0.01, 1000.0)
      .Range("duty", duty, 0.0, 1.0)
      .Range("bias_mm", bias_mm, 0.0, 1000.0)
      .Range("extra_noise_mm", extra_noise_mm, 0.0, 1000.0);
  return check.problems();
}

void AddFootFloorMultipath(const MultipathConfig& config, const std::vector<core::Vec3>& ankles_W,
                           const core::SensorPlacement& sensor, const PixelRays& rays,
                           core::DepthImage& depth) {
  if (!config.enabled || ankles_W.empty()) return;
  const int w = depth.width_px;
  const int h = depth.height_px;
  if (rays.width_px != w || rays.height_px != h) return;
  const core::CameraFrame camera(sensor);
  for (const core::Vec3& ankle_W : ankles_W) {
    const core::Vec3 ankle_C = camera.ToCamera(ankle_W);
    if (!(ankle_C.z > 0.1)) continue;
    // The image window that can hold points within radius_m of the ankle: its projection
    // +- the radius at the ankle's depth, with the lens's stretch allowed for (x 1.5).
    double u_c = 0.0, v_c = 0.0;
    core::ProjectToPixel(sensor.intrinsics, ankle_C, u_c, v_c);
    const double half_px = 1.5 * sensor.intrinsics.fx_px * config.radius_m /
                           std::max(ankle_C.z - config.radius_m, 0.1);
    const int u0 = std::max(0, static_cast<int>(std::floor(u_c - half_px)));
    const int u1 = std::min(w - 1, static_cast<int>(std::ceil(u_c + half_px)));
    const int v0 = std::max(0, static_cast<int>(std::floor(v_c - half_px)));
    const int v1 = std::min(h - 1, static_cast<int>(std::ceil(v_c + half_px)));
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        const std::size_t i =
            static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
        const double z_m = depth.depth_mm[i] * 1e-3;
        if (!(z_m > 0.0)) continue;
        // The pixel's point, in W: its height above the floor and its distance to the ankle.
        const core::Vec3 p_W =
            camera.ToWorld(core::Vec3{rays.x_over_z[i] * z_m, rays.y_over_z[i] * z_m, z_m});
        const double d_m = (p_W - ankle_W).Norm();
        if (p_W.z > config.height_m || d_m >= config.radius_m) continue;
        const double mm = depth.depth_mm[i] + config.bias_mm * (1.0 - d_m / config.radius_m);
        depth.depth_mm[i] = static_cast<std::uint16_t>(std::clamp(mm + 0.5, 1.0, 65535.0));
      }
    }
  }
}

bool ViewsOverlap(const core::SensorPlacement& a, const core::SensorPlacement& b) {
  // A point 3 m along `from`'s axis, in `to`'s image?
  auto sees = [](const core::SensorPlacement& from, const core::SensorPlacement& to) {
    const core::Vec3 ahead_W = core::CameraToWorld(from, core::Vec3{0.0, 0.0, 3.0});
    const core::Vec3 p_C = core::WorldToCamera(to, ahead_W);
    if (!(p_C.z > 0.5 && p_C.z < 4.5)) return false;
    double u = 0.0, v = 0.0;
    core::ProjectToPixel(to.intrinsics, p_C, u, v);
    return u >= 0.0 && v >= 0.0 && u < to.intrinsics.width_px && v < to.intrinsics.height_px;
  };
  return sees(a, b) || sees(b, a);
}

Interference::Interference(const InterferenceConfig& config, std::vector<double> phases)
    : config_(config), phases_(std::move(phases)) {
  core::ThrowIfInvalid("interference", config_.Problems());
}

int Interference::ActiveBeats(double t_s) const {
  if (!config_.enabled) return 0;
  int active = 0;
  for (const double phase : phases_) {
    const double cycle = t_s / config_.period_s + phase;
    if (cycle - std::floor(cycle) < config_.duty) ++active;
  }
  return active;
}

void Interference::Apply(double t_s, const core::CounterRng& draws, core::DepthImage& depth) const {
  const int beats = ActiveBeats(t_s);
  if (beats == 0) return;
  const double bias_mm = beats * config_.bias_mm;
  const double noise_mm = std::sqrt(static_cast<double>(beats)) * config_.extra_noise_mm;
  for (std::size_t i = 0; i < depth.depth_mm.size(); ++i) {
    std::uint16_t& mm = depth.depth_mm[i];
    if (mm == 0) continue;
    const double disturbed =
        mm + bias_mm + noise_mm * draws.Draw(static_cast<std::uint32_t>(i)).normal;
    mm = static_cast<std::uint16_t>(std::clamp(disturbed + 0.5, 1.0, 65535.0));
  }
}

}  // namespace trigait::sim
