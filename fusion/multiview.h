#pragma once
// Multi-view fusion of one point (docs/fusion.md). Each sensor's measurement is a 3D point with
// an anisotropic Gaussian error: precise across its viewing ray (sd sigma_across: the pixel),
// less so along it (sd sigma_along: the depth). With d_i the unit ray from sensor i to its point
// p_i, the view's information matrix is
//   W_i = (I - d_i d_i^T) / sigma_across_i^2 + d_i d_i^T / sigma_along_i^2,
// and the fused point minimises sum_i (p_i - x)^T W_i (p_i - x) (weighted least squares):
//   x = (sum_i W_i)^-1 sum_i W_i p_i,   covariance (sum_i W_i)^-1.
// Consistency: chi2 = sum_i (p_i - x)^T W_i (p_i - x) has 3 (n - 1) degrees of freedom when the
// views' errors are as stated. Its gate is the chi-square quantile at gate_z standard normal
// deviations (Wilson-Hilferty: k (1 - 2/(9k) + z sqrt(2/(9k)))^3). Consensus gating: while
// chi2 is over the gate and more than min_views views remain, the view whose removal lowers
// chi2 the most is dropped; one bad view among three or more is removed that way.
#include <Eigen/Core>
#include <cstdint>
#include <span>

#include "fusion/expected.h"

namespace trigait::fusion {

/// One sensor's measurement of the point, in the world frame W.
struct View {
  Eigen::Vector3d point_W_m = Eigen::Vector3d::Zero();   ///< the point the sensor measured
  Eigen::Vector3d sensor_W_m = Eigen::Vector3d::Zero();  ///< the sensor's optical centre
  double sigma_across_m = 0.0;  ///< sd across the viewing ray (> 0)
  double sigma_along_m = 0.0;   ///< sd along it (> 0)
};

struct MultiviewConfig {
  /// The consistency gate, in standard normal deviations of chi2's distribution (3.09: a good
  /// set of views fails it one time in a thousand).
  double gate_z = 3.09;
  /// Gating stops at this many views (at least 1); fewer views than this: kTooFewViews.
  int min_views = 2;
};

/// The fused point.
struct MultiviewFix {
  Eigen::Vector3d p_W_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Zero();
  double chi2 = 0.0;       ///< of the views used
  int dof = 0;             ///< 3 (views_used - 1)
  int views_used = 0;
  std::uint32_t dropped = 0;  ///< bit i set: view i was gated out
};

/// The chi-square quantile with `dof` degrees of freedom at `z` standard normal deviations
/// (Wilson-Hilferty; within 2 % for dof >= 3 at z = 3.09). 0 for dof <= 0.
double ChiSquareGate(int dof, double z);

/// Fuses `views` (at most 32). Fails with kNonFiniteInput, kInvalidReading (a sigma <= 0, a
/// point on its sensor), kTooFewViews (fewer than config.min_views), or kInconsistentViews
/// (chi2 over the gate with min_views views left).
Expected<MultiviewFix> FuseViews(std::span<const View> views, const MultiviewConfig& config = {});

/// The information matrix W of one view (see the header comment).
Eigen::Matrix3d ViewInformation(const View& view);
/// Its covariance: sigma_across^2 (I - d d^T) + sigma_along^2 d d^T.
Eigen::Matrix3d ViewCovariance(const View& view);

}  // namespace trigait::fusion
