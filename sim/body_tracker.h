#pragma once
// The Kinect SDK's body tracker, simulated from ground truth: for each tracked point, its
// camera-space position p_CJ (camera frame C: x right, y down, z forward; core::WorldToCamera),
// its sub-pixel depth-image position (core::ProjectToPixel: pinhole and the lens's distortion) and a tracking
// state (Microsoft's TrackingState):
//   NotTracked: outside the image or outside the valid range 0.5-4.5 m;
//   Inferred:   (occlusion mode) the depth image at the point's pixel is nearer than the point's
//               depth by more than occlusion_margin_m -- something else is in front of it (the
//               point's own limb surface lies within a limb radius, < 0.1 m, of its centre);
//   Tracked:    otherwise.
// Ideal mode: every point in the image and in range is Tracked. Positions are the exact joint
// centres in both modes (joint error models belong on top of this, see SENSOR_MODEL.md).
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/joint.h"
#include "core/sensor_frame.h"
#include "core/vec3.h"

namespace trigait::sim {

/// Body tracker model switches.
struct TrackerConfig {
  enum class Mode { kIdeal, kOcclusion } mode = Mode::kOcclusion;
  /// Depth image nearer than the joint's depth by more than this -> Inferred.
  double occlusion_margin_m = 0.15;
  /// Valid range of the tracker (the depth camera's range).
  double min_range_m = 0.5;
  double max_range_m = 4.5;

  /// A margin of 0-5 m, 0.01 m <= min_range_m < max_range_m <= 100 m.
  core::ConfigProblems Problems() const;
};

/// A point with its ground truth in W (metres).
struct TruePoint {
  core::JointId joint = core::JointId::kHipLeft;
  core::Vec3 p_W_m;
};

/// Tracks `points` as seen by `sensor`, given the sensor's rendered metric depth image
/// `depth_m` (row-major, size from the sensor's intrinsics, 0 = nothing; may be empty in ideal
/// mode). Returns one TrackedJoint per point in input order, or an empty vector when no point
/// is in view (no body). Throws std::invalid_argument for a bad config or a depth image of the
/// wrong size in occlusion mode.
std::vector<core::TrackedJoint> TrackPoints(const std::vector<TruePoint>& points,
                                            const core::SensorPlacement& sensor,
                                            const std::vector<float>& depth_m,
                                            const TrackerConfig& config);

}  // namespace trigait::sim
