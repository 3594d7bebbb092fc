#include "fusion/multiview.h"

#include <Eigen/Dense>
#include <cmath>

namespace trigait::fusion {
namespace {

constexpr int kMaxViews = 32;

// The weighted least-squares point of the views in `mask`, its information and chi2.
struct Solution {
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  double chi2 = 0.0;
  bool ok = false;
};
Solution Solve(std::span<const View> views, const Eigen::Matrix3d* W, std::uint32_t mask) {
  Solution s;
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < views.size(); ++i) {
    if ((mask >> i & 1U) == 0) continue;
    s.information += W[i];
    weighted += W[i] * views[i].point_W_m;
  }
  // The information of two or more views of distinct rays, or of one view, is positive
  // definite (each W_i is, for positive sigmas); LLT fails only on degenerate input.
  const Eigen::LLT<Eigen::Matrix3d> llt(s.information);
  if (llt.info() != Eigen::Success) return s;
  s.x = llt.solve(weighted);
  for (std::size_t i = 0; i < views.size(); ++i) {
    if ((mask >> i & 1U) == 0) continue;
    const Eigen::Vector3d r = views[i].point_W_m - s.x;
    s.chi2 += r.dot(W[i] * r);
  }
  s.ok = std::isfinite(s.chi2) && s.x.allFinite();
  return s;
}

int PopCount(std::uint32_t mask) {
  int count = 0;
  for (; mask != 0; mask &= mask - 1) ++count;
  return count;
}

}  // namespace

double ChiSquareGate(int dof, double z) {
  if (dof <= 0) return 0.0;
  const double k = dof;
  const double a = 2.0 / (9.0 * k);
  const double cube = 1.0 - a + z * std::sqrt(a);
  return k * cube * cube * cube;
}

Eigen::Matrix3d ViewInformation(const View& view) {
  const Eigen::Vector3d ray = view.point_W_m - view.sensor_W_m;
  const Eigen::Vector3d d = ray / ray.norm();
  const Eigen::Matrix3d along = d * d.transpose();
  return (Eigen::Matrix3d::Identity() - along) / (view.sigma_across_m * view.sigma_across_m) +
         along / (view.sigma_along_m * view.sigma_along_m);
}

Eigen::Matrix3d ViewCovariance(const View& view) {
  const Eigen::Vector3d ray = view.point_W_m - view.sensor_W_m;
  const Eigen::Vector3d d = ray / ray.norm();
  const Eigen::Matrix3d along = d * d.transpose();
  return view.sigma_across_m * view.sigma_across_m * (Eigen::Matrix3d::Identity() - along) +
         view.sigma_along_m * view.sigma_along_m * along;
}

Expected<MultiviewFix> FuseViews(std::span<const View> views, const MultiviewConfig& config) {
  const int n = static_cast<int>(views.size());
  const int min_views = config.min_views < 1 ? 1 : config.min_views;
  if (n > kMaxViews || !std::isfinite(config.gate_z)) return FusionError::kInvalidReading;
  if (n < min_views) return FusionError::kTooFewViews;
  Eigen::Matrix3d W[kMaxViews];
  for (int i = 0; i < n; ++i) {
    const View& view = views[static_cast<std::size_t>(i)];
    if (!view.point_W_m.allFinite() || !view.sensor_W_m.allFinite() ||
        !std::isfinite(view.sigma_across_m) || !std::isfinite(view.sigma_along_m)) {
      return FusionError::kNonFiniteInput;
    }
    if (!(view.sigma_across_m > 0.0) || !(view.sigma_along_m > 0.0) ||
        !((view.point_W_m - view.sensor_W_m).norm() > 0.0)) {
      return FusionError::kInvalidReading;
    }
    W[i] = ViewInformation(view);
  }
  std::uint32_t mask = n == 32 ? 0xFFFFFFFFU : (1U << n) - 1U;
  Solution best = Solve(views, W, mask);
  if (!best.ok) return FusionError::kNonFiniteResult;
  // Consensus gating: drop the view whose removal lowers chi2 the most, while over the gate
  // (one view has no test: 0 degrees of freedom).
  while (PopCount(mask) > 1 && best.chi2 > ChiSquareGate(3 * (PopCount(mask) - 1), config.gate_z) &&
         PopCount(mask) > min_views) {
    Solution candidate;
    std::uint32_t candidate_mask = 0;
    for (int i = 0; i < n; ++i) {
      if ((mask >> i & 1U) == 0) continue;
      const std::uint32_t without = mask & ~(1U << i);
      const Solution s = Solve(views, W, without);
      if (s.ok && (!candidate.ok || s.chi2 < candidate.chi2)) {
        candidate = s;
        candidate_mask = without;
      }
    }
    if (!candidate.ok) break;
    best = candidate;
    mask = candidate_mask;
  }
  const int used = PopCount(mask);
  if (used > 1 && best.chi2 > ChiSquareGate(3 * (used - 1), config.gate_z)) {
    return FusionError::kInconsistentViews;
  }
  MultiviewFix fix;
  fix.p_W_m = best.x;
  fix.covariance_m2 = best.information.inverse();
  fix.chi2 = best.chi2;
  fix.dof = 3 * (used - 1);
  fix.views_used = used;
  fix.dropped = (n == 32 ? 0xFFFFFFFFU : (1U << n) - 1U) & ~mask;
  return fix;
}

}  // namespace trigait::fusion
