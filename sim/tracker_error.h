#pragma once
// The Kinect SDK body tracker's errors, on top of the exact joints of TrackPoints. The SDK's
// skeleton is a learned per-frame estimate (Shotton et al.), not the anatomical joint centre:
// its error is modelled directly, not derived from the depth noise (SENSOR_MODEL.md, "Body
// tracker"). Every parameter without a published number is an engineering default, labelled [E]
// here and in docs/sensor_model.md. Effects, in the order they are applied to the true centre
// p (camera frame C of the sensor, metres):
//   1. common offset: the tracker's joint is not the joint centre (the SDK's hip is not the hip
//      joint centre). Drawn once per subject and joint, in the body's frame B (forward, left,
//      up: from the hips and the vertical), N(0, sd^2) per axis; the same for every sensor, so
//      no fusion can remove it.
//   2. view offset: the tracker places a joint behind the surface it sees, along its own
//      viewing ray: drawn once per sensor and joint, N(0, sd^2), along the ray.
//   3. Inferred joints are pulled toward their neighbours (the SDK computes them from the
//      surrounding joints): p += pull (mean of the neighbours - p), and their jitter is larger.
//      A knee's neighbours are its hip and ankle (the leg straightens); a hip's or an ankle's,
//      the same joint of the other leg (the hidden leg drawn onto the visible one) [E].
//   4. jitter: AR(1) per frame, e_k = rho e_{k-1} + sqrt(1 - rho^2) sigma n_k, independently
//      along the viewing ray and across it; sigma = sd_at_2m (d / 2 m) (1 + side_view_gain
//      (1 - cos a) / 2) with d the range and a the angle between the body's forward direction
//      and the direction to the camera (0: frontal view, 180 deg: from behind). Computed as the
//      AR(1)'s moving-average form truncated where rho^n < 1e-3 (variance renormalised), so
//      frame k's jitter depends only on k, not on which frames were asked for before.
//   5. outliers: with a probability per tracking state, a displacement uniform in a ball (a
//      Gaussian-plus-uniform mixture, as Wang et al. 2015 fit the SDK's errors).
//   6. left/right swaps: in a side view (a within side_view_deg of 90), the tracker labels the
//      legs the wrong way round in whole windows of `window_frames` frames, at a rate per window.
//   7. body lost: no body at all for a whole window, at a rate per window.
// The board's centre (kTarget, the static scene's tracked point) is no skeleton joint: effects
// 1, 2 and 4 only.
// The joint's pixel (u, v) follows from the erroneous p_C (what the SDK's coordinate mapper
// gives); a joint that leaves the image becomes NotTracked.
#include <array>
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/config_check.h"
#include "core/joint.h"
#include "core/sensor_frame.h"
#include "core/vec3.h"
#include "sim/body_tracker.h"

namespace trigait::sim {

/// The error sizes of one kind of joint, millimetres (standard deviations).
struct JointErrorSizes {
  double common_offset_mm = 0.0;  ///< per axis of the body frame, once per subject
  double view_offset_mm = 0.0;    ///< along the viewing ray, once per sensor
  double jitter_mm_at_2m = 0.0;   ///< across the ray, at 2 m, frontal view
};

/// Which effects are on, and their sizes. Defaults from SENSOR_MODEL.md's parametric model
/// [E, within the literature's ranges], calibrated on paper_static and paper_walk
/// (docs/sensor_model.md); everything is off unless `enabled`.
struct TrackerErrorConfig {
  bool enabled = true;
  bool offsets = true;
  bool jitter = true;
  bool inferred = true;
  bool outliers = true;
  bool swaps = true;
  bool body_loss = true;

  /// Hip 40, knee 25, ankle 30 mm of offset (SENSOR_MODEL.md [E]), split here into a common
  /// part (per axis sd, so |offset| ~ sqrt(3) sd) and a view part [E]; jitter at 2 m hip 10,
  /// knee 15, ankle 20 mm (SENSOR_MODEL.md [E]). The board's centre (kTarget) [E]: 6 mm.
  JointErrorSizes hip{20.0, 15.0, 10.0};
  JointErrorSizes knee{12.0, 10.0, 15.0};
  JointErrorSizes ankle{15.0, 12.0, 20.0};
  JointErrorSizes target{6.0, 6.0, 6.0};

  double jitter_rho_per_frame = 0.8;  ///< AR(1) coefficient per 33 ms frame [E]
  double along_ray_factor = 1.5;      ///< jitter along the ray / across it [E]
  double side_view_gain = 0.5;  ///< sigma x (1 + gain) seen from behind, x (1 + gain/2) side [E]
  double inferred_jitter_factor = 3.0;       ///< Inferred joints' jitter x this [E]
  double inferred_neighbour_pull = 0.3;      ///< share of the way toward the neighbours' mean [E]
  double outlier_rate_tracked = 0.01;        ///< per frame and joint [E]
  double outlier_rate_inferred = 0.10;       ///< per frame and joint [E]
  double outlier_radius_mm = 300.0;          ///< the uniform ball's radius [E]
  int window_frames = 15;                    ///< swaps and losses last whole windows (0.5 s) [E]
  double swap_rate_per_window = 0.02;        ///< in a side view [E]
  double side_view_deg = 30.0;               ///< side view: within this of 90 deg [E]
  double body_loss_rate_per_window = 0.005;  ///< [E]

  /// Sizes of 0-1000 mm, rho in [0, 0.99], factors 0-100, pull and rates in [0, 1], a radius of
  /// 0-5000 mm, windows of 1-3000 frames, side_view_deg 0-90.
  core::ConfigProblems Problems() const;
  /// The sizes for `joint`.
  const JointErrorSizes& SizesOf(core::JointId joint) const;
};

/// Applies TrackerErrorConfig's errors to a sensor's tracked joints, frame by frame.
class TrackerErrorModel {
 public:
  /// `subject_seed` fixes the subject's common offsets (the same for every sensor of a run),
  /// `sensor_seed` everything that belongs to this sensor. Throws std::invalid_argument for a
  /// bad config.
  TrackerErrorModel(const TrackerErrorConfig& config, std::uint64_t subject_seed,
                    std::uint64_t sensor_seed);
  /// No errors (a disabled config).
  TrackerErrorModel() : TrackerErrorModel(Disabled(), 0, 0) {}

  /// Frame `frame_index`'s errors applied to `joints`, TrackPoints' output for `points` (the
  /// same order; empty when no body is in view) as seen by `sensor`. A no-op when disabled.
  void Apply(std::uint64_t frame_index, const std::vector<TruePoint>& points,
             const core::SensorPlacement& sensor, std::vector<core::TrackedJoint>& joints) const;

  /// The common offset of `joint` in the body frame (forward, left, up), metres; zero when
  /// disabled or offsets are off.
  core::Vec3 CommonOffset(core::JointId joint) const;

  const TrackerErrorConfig& config() const { return config_; }

 private:
  static TrackerErrorConfig Disabled() {
    TrackerErrorConfig config;
    config.enabled = false;
    return config;
  }
  /// The unit-variance AR(1) values of frame `frame_index`, per joint slot: x along the ray,
  /// y and z across it (three independent processes per joint).
  std::array<core::Vec3, core::kJointCount> UnitJitter(std::uint64_t frame_index) const;

  TrackerErrorConfig config_;
  std::uint64_t sensor_seed_;
  core::Vec3 common_offset_m_[core::kJointCount];
  double view_offset_m_[core::kJointCount] = {};
  int jitter_taps_ = 1;
  double jitter_gain_ = 1.0;  // renormalises the truncated moving average to unit variance
};

}  // namespace trigait::sim
