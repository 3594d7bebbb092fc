#include "sim/tracker_error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "core/random.h"

namespace trigait::sim {
namespace {

constexpr std::size_t JointSlot(core::JointId joint) { return static_cast<std::size_t>(joint); }

// The leg partner of a joint (hip_left <-> hip_right ...); the target has none.
core::JointId MirrorOf(core::JointId joint) {
  switch (joint) {
    case core::JointId::kHipLeft:
      return core::JointId::kHipRight;
    case core::JointId::kHipRight:
      return core::JointId::kHipLeft;
    case core::JointId::kKneeLeft:
      return core::JointId::kKneeRight;
    case core::JointId::kKneeRight:
      return core::JointId::kKneeLeft;
    case core::JointId::kAnkleLeft:
      return core::JointId::kAnkleRight;
    case core::JointId::kAnkleRight:
      return core::JointId::kAnkleLeft;
    case core::JointId::kTarget:
      return core::JointId::kTarget;
  }
  return joint;
}

// The joints an Inferred joint is drawn toward [E]. A knee: its hip and ankle (their mean: the
// leg straightens). A hip or an ankle, at the end of the six-joint chain: the same joint of the
// other leg (the hidden leg is drawn onto the visible one, the SDK's failure in side views);
// drawing it toward its one leg neighbour would move it most of a bone's length.
std::vector<core::JointId> NeighboursOf(core::JointId joint) {
  using core::JointId;
  switch (joint) {
    case JointId::kKneeLeft:
      return {JointId::kHipLeft, JointId::kAnkleLeft};
    case JointId::kKneeRight:
      return {JointId::kHipRight, JointId::kAnkleRight};
    case JointId::kHipLeft:
    case JointId::kHipRight:
    case JointId::kAnkleLeft:
    case JointId::kAnkleRight:
      return {MirrorOf(joint)};
    case JointId::kTarget:
      return {};
  }
  return {};
}

// The body frame B in W: left from the right hip to the left one (horizontal), up = world up,
// forward = left x up. Without hips (the board), B = W.
struct BodyFrame {
  core::Vec3 forward{1.0, 0.0, 0.0}, left{0.0, 1.0, 0.0}, up{0.0, 0.0, 1.0};
  bool is_body = false;
};
BodyFrame BodyFrameOf(const std::vector<TruePoint>& points) {
  BodyFrame frame;
  const TruePoint* hip_left = nullptr;
  const TruePoint* hip_right = nullptr;
  for (const TruePoint& point : points) {
    if (point.joint == core::JointId::kHipLeft) hip_left = &point;
    if (point.joint == core::JointId::kHipRight) hip_right = &point;
  }
  if (hip_left == nullptr || hip_right == nullptr) return frame;
  core::Vec3 left = hip_left->p_W_m - hip_right->p_W_m;
  left.z = 0.0;
  if (!(left.Norm() > 1e-6)) return frame;
  frame.left = (1.0 / left.Norm()) * left;
  frame.forward = frame.left.Cross(frame.up);
  frame.is_body = true;
  return frame;
}

std::string StreamName(const char* what, std::int64_t index) {
  return std::string("tracker ") + what + "/" + std::to_string(index);
}

}  // namespace

core::ConfigProblems TrackerErrorConfig::Problems() const {
  core::ConfigCheck check;
  const std::pair<const char*, const JointErrorSizes*> kinds[] = {
      {"hip", &hip}, {"knee", &knee}, {"ankle", &ankle}, {"target", &target}};
  for (const auto& [name, sizes] : kinds) {
    const std::string prefix = std::string(name) + ".";
    check.Range(prefix + "common_offset_mm", sizes->common_offset_mm, 0.0, 1000.0)
        .Range(prefix + "view_offset_mm", sizes->view_offset_mm, 0.0, 1000.0)
        .Range(prefix + "jitter_mm_at_2m", sizes->jitter_mm_at_2m, 0.0, 1000.0);
  }
  check.Range("jitter_rho_per_frame", jitter_rho_per_frame, 0.0, 0.99)
      .Range("along_ray_factor", along_ray_factor, 0.0, 100.0)
      .Range("side_view_gain", side_view_gain, 0.0, 100.0)
      .Range("inferred_jitter_factor", inferred_jitter_factor, 0.0, 100.0)
      .Range("inferred_neighbour_pull", inferred_neighbour_pull, 0.0, 1.0)
      .Range("outlier_rate_tracked", outlier_rate_tracked, 0.0, 1.0)
      .Range("outlier_rate_inferred", outlier_rate_inferred, 0.0, 1.0)
      .Range("outlier_radius_mm", outlier_radius_mm, 0.0, 5000.0)
      .IntRange("window_frames", window_frames, 1, 3000)
      .Range("swap_rate_per_window", swap_rate_per_window, 0.0, 1.0)
      .Range("side_view_deg", side_view_deg, 0.0, 90.0)
      .Range("body_loss_rate_per_window", body_loss_rate_per_window, 0.0, 1.0);
  return check.problems();
}

const JointErrorSizes& TrackerErrorConfig::SizesOf(core::JointId joint) const {
  switch (joint) {
    case core::JointId::kHipLeft:
    case core::JointId::kHipRight:
      return hip;
    case core::JointId::kKneeLeft:
    case core::JointId::kKneeRight:
      return knee;
    case core::JointId::kAnkleLeft:
    case core::JointId::kAnkleRight:
      return ankle;
    case core::JointId::kTarget:
      return target;
  }
  return target;
}

TrackerErrorModel::TrackerErrorModel(const TrackerErrorConfig& config, std::uint64_t subject_seed,
                                     std::uint64_t sensor_seed)
    : config_(config), sensor_seed_(sensor_seed) {
  core::ThrowIfInvalid("tracker_error", config_.Problems());
  // The subject's offsets (one stream for all sensors) and this sensor's view offsets, drawn
  // for every joint slot whether the scene tracks it or not, so the draws never shift.
  core::Rng subject = core::Rng::Derive(subject_seed, "tracker common offsets");
  core::Rng view = core::Rng::Derive(sensor_seed, "tracker view offsets");
  for (int slot = 0; slot < core::kJointCount; ++slot) {
    const JointErrorSizes& sizes = config_.SizesOf(static_cast<core::JointId>(slot));
    const double common_sd_m = sizes.common_offset_mm * 1e-3;
    common_offset_m_[slot] = {subject.Normal(0.0, common_sd_m), subject.Normal(0.0, common_sd_m),
                              subject.Normal(0.0, common_sd_m)};
    view_offset_m_[slot] = view.Normal(0.0, sizes.view_offset_mm * 1e-3);
  }
  // AR(1) as its moving average e_k = sum_i rho^i n_{k-i}, truncated at rho^taps < 1e-3 and
  // scaled to unit variance: Var = sum_i rho^(2i) = (1 - rho^(2 taps)) / (1 - rho^2).
  const double rho = config_.jitter_rho_per_frame;
  jitter_taps_ = rho > 0.0 ? static_cast<int>(std::ceil(std::log(1e-3) / std::log(rho))) : 1;
  double variance = 0.0;
  for (int i = 0; i < jitter_taps_; ++i) variance += std::pow(rho, 2 * i);
  jitter_gain_ = 1.0 / std::sqrt(variance);
}

core::Vec3 TrackerErrorModel::CommonOffset(core::JointId joint) const {
  if (!config_.enabled || !config_.offsets) return {};
  return common_offset_m_[JointSlot(joint)];
}

std::array<core::Vec3, core::kJointCount> TrackerErrorModel::UnitJitter(
    std::uint64_t frame_index) const {
  // Frame m's innovations: one stream per frame, three normals per joint slot in slot order.
  std::array<core::Vec3, core::kJointCount> sum{};
  double weight = 1.0;
  for (int i = 0; i < jitter_taps_; ++i) {
    const std::int64_t m = static_cast<std::int64_t>(frame_index) - i;
    core::Rng innovations = core::Rng::Derive(sensor_seed_, StreamName("jitter", m));
    for (core::Vec3& e : sum) {
      const core::Vec3 n{innovations.Normal01(), innovations.Normal01(), innovations.Normal01()};
      e = e + weight * n;
    }
    weight *= config_.jitter_rho_per_frame;
  }
  for (core::Vec3& e : sum) e = jitter_gain_ * e;
  return sum;
}

void TrackerErrorModel::Apply(std::uint64_t frame_index, const std::vector<TruePoint>& points,
                              const core::SensorPlacement& sensor,
                              std::vector<core::TrackedJoint>& joints) const {
  if (!config_.enabled || joints.empty()) return;
  const core::CameraIntrinsics& k = sensor.intrinsics;
  const auto window = static_cast<std::int64_t>(frame_index) / config_.window_frames;
  core::Rng window_rng = core::Rng::Derive(sensor_seed_, StreamName("window", window));
  const bool swap_window = window_rng.Uniform01() < config_.swap_rate_per_window;
  const bool lost_window = window_rng.Uniform01() < config_.body_loss_rate_per_window;
  // The board's centre (kTarget) is not a skeleton joint: it has offsets and jitter, but no
  // outliers, swaps or lost bodies.
  const bool is_body = std::any_of(points.begin(), points.end(), [](const TruePoint& point) {
    return point.joint != core::JointId::kTarget;
  });
  // 7. The body lost for the whole window.
  if (config_.body_loss && lost_window && is_body) {
    joints.clear();
    return;
  }
  const BodyFrame body = BodyFrameOf(points);
  auto true_point = [&points](core::JointId joint, core::Vec3& p_W) {
    for (const TruePoint& point : points) {
      if (point.joint == joint) {
        p_W = point.p_W_m;
        return true;
      }
    }
    return false;
  };
  core::Rng outlier_rng = core::Rng::Derive(
      sensor_seed_, StreamName("outlier", static_cast<std::int64_t>(frame_index)));
  bool side_view = false;
  const core::CameraFrame camera(sensor);
  const std::array<core::Vec3, core::kJointCount> unit_jitter =
      config_.jitter ? UnitJitter(frame_index) : std::array<core::Vec3, core::kJointCount>{};
  for (std::size_t i = 0; i < joints.size() && i < points.size(); ++i) {
    core::TrackedJoint& joint = joints[i];
    const core::Vec3 p_true_W = points[i].p_W_m;
    const std::size_t slot = JointSlot(points[i].joint);
    const JointErrorSizes& sizes = config_.SizesOf(points[i].joint);
    // The outlier draws of every joint, whatever its state, so that they never shift.
    const double outlier_draw = outlier_rng.Uniform01();
    core::Vec3 outlier_direction{outlier_rng.Normal01(), outlier_rng.Normal01(),
                                 outlier_rng.Normal01()};
    const double outlier_radius_draw = outlier_rng.Uniform01();
    if (joint.state == core::TrackingState::kNotTracked) continue;
    const bool inferred = joint.state == core::TrackingState::kInferred;

    // The viewing ray in W and two directions across it (horizontal, then the third).
    const core::Vec3 to_point = p_true_W - sensor.p_WC_m;
    const double range_m = to_point.Norm();
    const core::Vec3 ray = (1.0 / range_m) * to_point;
    core::Vec3 across_h = ray.Cross(core::Vec3{0.0, 0.0, 1.0});
    across_h = (1.0 / across_h.Norm()) * across_h;
    const core::Vec3 across_v = across_h.Cross(ray);
    // The view angle: between the body's forward direction and the direction to the camera.
    const double cos_view = body.is_body ? -ray.Dot(body.forward) : 1.0;
    if (body.is_body &&
        std::abs(cos_view) < std::sin(config_.side_view_deg * std::numbers::pi / 180.0)) {
      side_view = true;
    }

    core::Vec3 p_W = p_true_W;
    // 1-2. The subject's common offset (body frame) and this view's offset along the ray.
    if (config_.offsets) {
      const core::Vec3& o = common_offset_m_[slot];
      p_W = p_W + o.x * body.forward + o.y * body.left + o.z * body.up;
      p_W = p_W + view_offset_m_[slot] * ray;
    }
    // 3. Inferred: pulled toward the neighbours' mean.
    double jitter_factor = 1.0;
    if (config_.inferred && inferred) {
      core::Vec3 sum;
      int count = 0;
      for (core::JointId neighbour : NeighboursOf(points[i].joint)) {
        core::Vec3 p_neighbour;
        if (true_point(neighbour, p_neighbour)) {
          sum = sum + p_neighbour;
          ++count;
        }
      }
      if (count > 0) p_W = p_W + config_.inferred_neighbour_pull * ((1.0 / count) * sum - p_W);
      jitter_factor = config_.inferred_jitter_factor;
    }
    // 4. AR(1) jitter, along and across the ray, growing with range and away from frontal.
    if (config_.jitter) {
      const double sigma_m = sizes.jitter_mm_at_2m * 1e-3 * (range_m / 2.0) *
                             (1.0 + config_.side_view_gain * (1.0 - cos_view) / 2.0) *
                             jitter_factor;
      const core::Vec3& e = unit_jitter[slot];
      p_W =
          p_W + sigma_m * (config_.along_ray_factor * e.x * ray + e.y * across_h + e.z * across_v);
    }
    // 5. Outliers: uniform in a ball (direction uniform, radius R cbrt(u)).
    const double outlier_rate =
        inferred ? config_.outlier_rate_inferred : config_.outlier_rate_tracked;
    if (config_.outliers && points[i].joint != core::JointId::kTarget &&
        outlier_draw < outlier_rate && outlier_direction.Norm() > 0.0) {
      outlier_direction = (1.0 / outlier_direction.Norm()) * outlier_direction;
      p_W = p_W +
            config_.outlier_radius_mm * 1e-3 * std::cbrt(outlier_radius_draw) * outlier_direction;
    }
    joint.p_CJ_m = camera.ToCamera(p_W);
  }

  // 6. Left/right swaps in a side view: each label takes its mirror joint's report.
  if (config_.swaps && swap_window && side_view) {
    const std::vector<core::TrackedJoint> reported = joints;
    for (core::TrackedJoint& joint : joints) {
      const core::JointId mirror = MirrorOf(joint.joint);
      for (const core::TrackedJoint& other : reported) {
        if (other.joint == mirror && mirror != joint.joint) {
          const core::JointId label = joint.joint;
          joint = other;
          joint.joint = label;
        }
      }
    }
  }

  // The pixel follows from the erroneous joint; one that left the image is NotTracked.
  for (core::TrackedJoint& joint : joints) {
    if (joint.state == core::TrackingState::kNotTracked) continue;
    const core::Vec3& p = joint.p_CJ_m;
    if (!(p.z > 0.0)) {
      joint.state = core::TrackingState::kNotTracked;
      continue;
    }
    core::ProjectToPixel(k, p, joint.u_px, joint.v_px);
    if (!k.ContainsPixel(joint.u_px, joint.v_px)) {
      joint.state = core::TrackingState::kNotTracked;
    }
  }
}

}  // namespace trigait::sim
