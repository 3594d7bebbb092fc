#include "sim/body_tracker.h"

#include <cmath>
#include <stdexcept>

namespace trigait::sim {

core::ConfigProblems TrackerConfig::Problems() const {
  core::ConfigCheck check;
  check.Range("occlusion_margin_m", occlusion_margin_m, 0.0, 5.0)
      .Range("min_range_m", min_range_m, 0.01, 100.0)
      .Range("max_range_m", max_range_m, 0.01, 100.0)
      .Require(max_range_m > min_range_m, "max_range_m", "must be larger than min_range_m");
  return check.problems();
}

std::vector<core::TrackedJoint> TrackPoints(const std::vector<TruePoint>& points,
                                            const core::SensorPlacement& sensor,
                                            const std::vector<float>& depth_m,
                                            const TrackerConfig& config) {
  const core::CameraIntrinsics& k = sensor.intrinsics;
  core::ThrowIfInvalid("tracker", config.Problems());
  const bool occlusion = config.mode == TrackerConfig::Mode::kOcclusion;
  const std::size_t pixels = static_cast<std::size_t>(std::max(k.width_px, 0)) *
                             static_cast<std::size_t>(std::max(k.height_px, 0));
  if (occlusion && depth_m.size() != pixels) {
    throw std::invalid_argument("tracker: depth image has " + std::to_string(depth_m.size()) +
                                " pixels, sensor " + sensor.name + " has " +
                                std::to_string(pixels));
  }
  std::vector<core::TrackedJoint> joints;
  joints.reserve(points.size());
  const core::CameraFrame camera(sensor);
  bool any_in_view = false;
  for (const TruePoint& point : points) {
    core::TrackedJoint joint;
    joint.joint = point.joint;
    joint.p_CJ_m = camera.ToCamera(point.p_W_m);
    const core::Vec3& p = joint.p_CJ_m;
    joint.state = core::TrackingState::kNotTracked;
    if (p.IsFinite() && p.z > 0.0) {
      core::ProjectToPixel(k, p, joint.u_px, joint.v_px);
      // Pixel (u, v) covers [u - 0.5, u + 0.5): floor(x + 0.5), not lround, which rounds
      // -0.5 (the image's left or top edge) to -1, outside the image.
      const long u = static_cast<long>(std::floor(joint.u_px + 0.5));
      const long v = static_cast<long>(std::floor(joint.v_px + 0.5));
      const bool in_image = k.ContainsPixel(joint.u_px, joint.v_px);
      const bool in_range = p.z >= config.min_range_m && p.z <= config.max_range_m;
      if (in_image && in_range) {
        joint.state = core::TrackingState::kTracked;
        if (occlusion) {
          const double surface =
              depth_m[static_cast<std::size_t>(v) * static_cast<std::size_t>(k.width_px) +
                      static_cast<std::size_t>(u)];
          if (surface > 0.0 && surface < p.z - config.occlusion_margin_m) {
            joint.state = core::TrackingState::kInferred;
          }
        }
        any_in_view = true;
      }
    }
    joints.push_back(joint);
  }
  if (!any_in_view) joints.clear();
  return joints;
}

}  // namespace trigait::sim
