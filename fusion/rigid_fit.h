#pragma once
// Robust fits for calibration (docs/fusion.md, "Calibration from the walk"): a plane through 3D
// points, and a rigid motion of the horizontal plane (a heading and a shift) between two sets
// of corresponding points, each by RANSAC (Fischler and Bolles 1981) followed by a least-squares
// refit on the inliers:
// - plane: the refit is the total least squares plane through the inliers: its normal is the
//   eigenvector of the smallest eigenvalue of their scatter matrix, through their centroid;
// - rigid 2D: the refit is iteratively reweighted least squares: Tukey's biweight of each
//   pair's residual over its group's robust scale (pairs of one group, e.g. one kind of joint,
//   share a noise level), each step Umeyama's weighted closed form without scale (Umeyama
//   1991; in 2D the angle is atan2(sum w a'_i x b'_i, sum w a'_i . b'_i) of the centred pairs),
//   which minimises sum_i w_i |R a_i + t - b_i|^2 over rotations R and shifts t.
//   (Eigen::umeyama computes the unweighted one through an SVD; GCC 12 warns falsely inside it
//   for 2 x N matrices under -Werror.)
// Deterministic: the samples are drawn from a generator seeded by the caller.
#include <Eigen/Core>
#include <cstdint>
#include <span>

#include "fusion/expected.h"

namespace trigait::fusion {

struct RansacConfig {
  double inlier_distance_m = 0.01;  ///< a point within this of the model is an inlier
  int iterations = 200;             ///< random minimal samples tried
  std::uint64_t seed = 1;           ///< the sampler's seed
};

/// A plane n . p + d = 0 with unit normal n.
struct PlaneFit {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset_m = 0.0;  ///< d
  int inliers = 0;
  double rms_m = 0.0;  ///< of the inliers' distances to the refitted plane
};

/// The plane with the most inliers among `points` whose normal is within `max_tilt_rad` of
/// `expected_normal` (either sign; the result's normal is turned toward it). Fails with
/// kTooFewViews (fewer than 3 points or no plane with at least 3 inliers), kNonFiniteInput.
Expected<PlaneFit> FitPlane(std::span<const Eigen::Vector3d> points,
                            const Eigen::Vector3d& expected_normal, double max_tilt_rad,
                            const RansacConfig& config);

/// b ~ R(angle) a + t in the plane.
struct RigidFit2D {
  double angle_rad = 0.0;
  Eigen::Vector2d shift_m = Eigen::Vector2d::Zero();
  int inliers = 0;
  double rms_m = 0.0;  ///< of the inliers' residuals |R a + t - b|
};

/// The rigid motion taking `from` onto `to` (pairs by index): RANSAC's motion with the most
/// pairs within the inlier distance, refitted by IRLS; `groups` (empty: one group) gives each
/// pair's noise group, 0-1000. `inliers` counts the pairs with a weight. Fails with
/// kTooFewViews (fewer than 2 pairs, sizes that differ, fewer than 2 RANSAC inliers),
/// kNonFiniteInput, kInvalidReading (a group outside 0-1000).
Expected<RigidFit2D> FitRigid2D(std::span<const Eigen::Vector2d> from,
                                std::span<const Eigen::Vector2d> to, std::span<const int> groups,
                                const RansacConfig& config);

}  // namespace trigait::fusion
