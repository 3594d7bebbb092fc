#pragma once
// Range-only least squares (the paper's cited extension of trilateration, docs/fusion.md): the
// point x whose distances to N >= 3 sensors in any pose best match the measured ranges,
//   minimise  sum_i ((|x - s_i| - r_i) / sigma_i)^2,
// by Gauss-Newton: with e_i = (|x - s_i| - r_i) / sigma_i and J_i = (x - s_i)^T / (|x - s_i|
// sigma_i), each step solves (J^T J) delta = -J^T e. The covariance of the fix is (J^T J)^-1 at
// the solution. Sensors on one plane leave a mirror pair of solutions; the start decides which
// one is found (RangeStart puts it on the side of a hint).
#include <Eigen/Core>
#include <span>

#include "fusion/expected.h"

namespace trigait::fusion {

/// One sensor's range to the point.
struct RangeObservation {
  Eigen::Vector3d sensor_W_m = Eigen::Vector3d::Zero();
  double range_m = 0.0;  ///< > 0
  double sigma_m = 0.0;  ///< > 0
};

struct LeastSquaresConfig {
  int max_iterations = 20;
  double tolerance_m = 1e-9;  ///< stop when a step is shorter than this
  /// (J^T J)'s smallest to largest eigenvalue ratio below this: the point is not determined
  /// (e.g. on the plane of coplanar sensors, where the ranges do not fix its height).
  double min_conditioning = 1e-10;
};

struct RangeFix {
  Eigen::Vector3d p_W_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Zero();
  int iterations = 0;
  double rms_residual_m = 0.0;  ///< sqrt(mean (|x - s_i| - r_i)^2)
};

/// Gauss-Newton from `start_W_m`. Fails with kTooFewViews (fewer than 3), kNonFiniteInput,
/// kInvalidReading (a range or sigma <= 0), kDegenerateGeometry (J^T J ill-conditioned),
/// kNoConvergence (max_iterations without a short enough step).
Expected<RangeFix> LeastSquaresRanges(std::span<const RangeObservation> observations,
                                      const Eigen::Vector3d& start_W_m,
                                      const LeastSquaresConfig& config = {});

/// A start for LeastSquaresRanges: the spheres' equations minus the first one's are linear,
/// 2 (s_i - s_1)^T x = r_1^2 - r_i^2 + |s_i|^2 - |s_1|^2, solved in the least-squares sense.
/// Sensors on one plane (or only three) leave the direction n normal to it free: x = x_0 + t n
/// with x_0 on that plane and t from the first sphere, the root on the side of the plane where
/// `side_hint_W_m` is (the point on the plane when the spheres do not reach it). Fails with
/// kTooFewViews, kNonFiniteInput, kDegenerateGeometry (collinear sensors).
Expected<Eigen::Vector3d> RangeStart(std::span<const RangeObservation> observations,
                                     const Eigen::Vector3d& side_hint_W_m);

/// RangeStart's linear system's geometry: the eigen decomposition of A^T A, whose rows
/// 2 (s_i - s_1)^T depend on the sensors' positions alone, so that a caller fusing the same
/// sensors cycle after cycle works it out once.
struct RangeStartBasis {
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  ///< ascending
  Eigen::Matrix3d eigenvectors = Eigen::Matrix3d::Identity();
  int rank = 0;  ///< directions determined (eigenvalues above 1e-12 of the largest)
};

/// The basis of `sensors_W_m` (the observations' sensors, in their order); rank 0 for fewer
/// than 2 or a non-finite position.
RangeStartBasis MakeRangeStartBasis(std::span<const Eigen::Vector3d> sensors_W_m);

/// RangeStart with the basis of the observations' sensors (MakeRangeStartBasis of them, in
/// order): the same point to the bit and the same errors.
Expected<Eigen::Vector3d> RangeStart(std::span<const RangeObservation> observations,
                                     const Eigen::Vector3d& side_hint_W_m,
                                     const RangeStartBasis& basis);

}  // namespace trigait::fusion
