#include "fusion/rigid_fit.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace trigait::fusion {
namespace {

// `count` distinct indices below n (n >= count).
void DrawDistinct(std::mt19937_64& rng, int n, int count, int* out) {
  std::uniform_int_distribution<int> pick(0, n - 1);
  for (int k = 0; k < count; ++k) {
    bool repeated = true;
    while (repeated) {
      out[k] = pick(rng);
      repeated = false;
      for (int j = 0; j < k; ++j) repeated = repeated || out[j] == out[k];
    }
  }
}

// The total least squares plane through `points`: the scatter matrix's eigenvector of the
// smallest eigenvalue, through the centroid; `rms_m` the points' distances' rms.
void RefitPlane(const std::vector<Eigen::Vector3d>& points, Eigen::Vector3d& normal,
                double& offset_m, double& rms_m) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) scatter += (p - centroid) * (p - centroid).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  normal = solver.eigenvectors().col(0).normalized();  // eigenvalues ascending
  offset_m = -normal.dot(centroid);
  double sum_m2 = 0.0;
  for (const Eigen::Vector3d& p : points) sum_m2 += std::pow(normal.dot(p) + offset_m, 2);
  rms_m = std::sqrt(sum_m2 / static_cast<double>(points.size()));
}

}  // namespace

Expected<PlaneFit> FitPlane(std::span<const Eigen::Vector3d> points,
                            const Eigen::Vector3d& expected_normal, double max_tilt_rad,
                            const RansacConfig& config) {
  if (points.size() < 3) return FusionError::kTooFewViews;
  for (const Eigen::Vector3d& p : points) {
    if (!p.allFinite()) return FusionError::kNonFiniteInput;
  }
  if (!expected_normal.allFinite() || expected_normal.norm() == 0.0) {
    return FusionError::kNonFiniteInput;
  }
  const Eigen::Vector3d expected = expected_normal.normalized();
  const double min_cos = std::cos(max_tilt_rad);
  const int n = static_cast<int>(points.size());
  std::mt19937_64 rng(config.seed);

  // RANSAC: planes through 3 random points, tilted at most max_tilt from the expected normal;
  // the one with the most points within the inlier distance wins.
  int best_count = 0;
  Eigen::Vector3d best_normal = expected;
  double best_offset = 0.0;
  for (int iteration = 0; iteration < config.iterations; ++iteration) {
    int sample[3];
    DrawDistinct(rng, n, 3, sample);
    const Eigen::Vector3d a = points[static_cast<std::size_t>(sample[0])];
    const Eigen::Vector3d cross = (points[static_cast<std::size_t>(sample[1])] - a)
                                      .cross(points[static_cast<std::size_t>(sample[2])] - a);
    if (cross.norm() < 1e-12) continue;  // (nearly) collinear sample
    Eigen::Vector3d normal = cross.normalized();
    if (normal.dot(expected) < 0.0) normal = -normal;
    if (normal.dot(expected) < min_cos) continue;
    const double offset = -normal.dot(a);
    int count = 0;
    for (const Eigen::Vector3d& p : points) {
      count += std::abs(normal.dot(p) + offset) <= config.inlier_distance_m ? 1 : 0;
    }
    if (count > best_count) {
      best_count = count;
      best_normal = normal;
      best_offset = offset;
    }
  }
  if (best_count < 3) return FusionError::kTooFewViews;

  // Refit on the inliers, twice (the refitted plane may take in a few more).
  PlaneFit fit;
  fit.normal = best_normal;
  fit.offset_m = best_offset;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Eigen::Vector3d> inliers;
    for (const Eigen::Vector3d& p : points) {
      if (std::abs(fit.normal.dot(p) + fit.offset_m) <= config.inlier_distance_m) {
        inliers.push_back(p);
      }
    }
    if (inliers.size() < 3) break;
    Eigen::Vector3d normal;
    double offset = 0.0;
    RefitPlane(inliers, normal, offset, fit.rms_m);
    if (normal.dot(expected) < 0.0) {
      normal = -normal;
      offset = -offset;
    }
    fit.normal = normal;
    fit.offset_m = offset;
    fit.inliers = static_cast<int>(inliers.size());
  }
  if (!fit.normal.allFinite() || !std::isfinite(fit.offset_m)) return FusionError::kNonFiniteResult;
  return fit;
}

Expected<RigidFit2D> FitRigid2D(std::span<const Eigen::Vector2d> from,
                                std::span<const Eigen::Vector2d> to, std::span<const int> groups,
                                const RansacConfig& config) {
  if (from.size() != to.size() || from.size() < 2) return FusionError::kTooFewViews;
  if (!groups.empty() && groups.size() != from.size()) return FusionError::kTooFewViews;
  for (const int g : groups) {
    if (g < 0 || g > 1000) return FusionError::kInvalidReading;
  }
  for (std::size_t i = 0; i < from.size(); ++i) {
    if (!from[i].allFinite() || !to[i].allFinite()) return FusionError::kNonFiniteInput;
  }
  const int n = static_cast<int>(from.size());
  std::mt19937_64 rng(config.seed);
  const double limit_m2 = config.inlier_distance_m * config.inlier_distance_m;
  // The inliers of a motion (angle, shift).
  auto inliers_of = [&](double angle, const Eigen::Vector2d& shift, std::vector<int>* list) {
    const Eigen::Rotation2Dd rotation(angle);
    int count = 0;
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if ((rotation * from[k] + shift - to[k]).squaredNorm() <= limit_m2) {
        ++count;
        if (list != nullptr) list->push_back(i);
      }
    }
    return count;
  };

  // RANSAC: the motion of 2 random pairs (the angle between their difference vectors, then
  // the shift of their midpoints).
  int best_count = 0;
  double best_angle = 0.0;
  Eigen::Vector2d best_shift = Eigen::Vector2d::Zero();
  for (int iteration = 0; iteration < config.iterations; ++iteration) {
    int sample[2];
    DrawDistinct(rng, n, 2, sample);
    const auto i = static_cast<std::size_t>(sample[0]);
    const auto j = static_cast<std::size_t>(sample[1]);
    const Eigen::Vector2d da = from[j] - from[i];
    const Eigen::Vector2d db = to[j] - to[i];
    if (da.norm() < 1e-9 || db.norm() < 1e-9) continue;
    const double angle = std::atan2(db.y(), db.x()) - std::atan2(da.y(), da.x());
    const Eigen::Vector2d shift =
        0.5 * (to[i] + to[j]) - Eigen::Rotation2Dd(angle) * (0.5 * (from[i] + from[j]));
    const int count = inliers_of(angle, shift, nullptr);
    if (count > best_count) {
      best_count = count;
      best_angle = angle;
      best_shift = shift;
    }
  }
  if (best_count < 2) return FusionError::kTooFewViews;

  // Refit: iteratively reweighted least squares from the RANSAC motion. Each group's scale
  // is robust (its residuals' median |r| / 1.1774, the median of a 2D Gaussian's |r| being
  // 1.1774 sigma), each pair's weight Tukey's biweight of u = |r| / (c sigma), c = 4.685
  // (95 % efficiency at the Gaussian), w = (1 - u^2)^2 / sigma^2 for u < 1, else 0. The
  // weighted motion is Umeyama's solution in 2D: with the weighted means and the centred
  // pairs a', b', the rotation maximising sum w b'^T R a' has angle
  // atan2(sum w a' x b', sum w a' . b'), and t = mean(b) - R mean(a).
  constexpr double kTukeyC = 4.685;
  constexpr double kRayleighMedian = 1.1774;
  int group_count = 1;
  for (const int g : groups) group_count = std::max(group_count, g + 1);
  const auto group_of = [&](std::size_t i) { return groups.empty() ? 0 : groups[i]; };
  RigidFit2D fit;
  fit.angle_rad = best_angle;
  fit.shift_m = best_shift;
  std::vector<double> residual_m(from.size());
  std::vector<double> weight(from.size());
  for (int pass = 0; pass < 20; ++pass) {
    const Eigen::Rotation2Dd rotation(fit.angle_rad);
    std::vector<std::vector<double>> by_group(static_cast<std::size_t>(group_count));
    for (std::size_t i = 0; i < from.size(); ++i) {
      residual_m[i] = (rotation * from[i] + fit.shift_m - to[i]).norm();
      by_group[static_cast<std::size_t>(group_of(i))].push_back(residual_m[i]);
    }
    std::vector<double> sigma_m(static_cast<std::size_t>(group_count), 0.0);
    for (std::size_t g = 0; g < by_group.size(); ++g) {
      std::vector<double>& r = by_group[g];
      if (r.empty()) continue;
      std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
      sigma_m[g] = std::max(r[r.size() / 2] / kRayleighMedian, 1e-9);
    }
    double weight_sum = 0.0;
    Eigen::Vector2d mean_from = Eigen::Vector2d::Zero();
    Eigen::Vector2d mean_to = Eigen::Vector2d::Zero();
    int used = 0;
    for (std::size_t i = 0; i < from.size(); ++i) {
      const double sigma = sigma_m[static_cast<std::size_t>(group_of(i))];
      const double u = residual_m[i] / (kTukeyC * sigma);
      weight[i] = u < 1.0 ? std::pow(1.0 - u * u, 2) / (sigma * sigma) : 0.0;
      if (weight[i] == 0.0) continue;
      ++used;
      weight_sum += weight[i];
      mean_from += weight[i] * from[i];
      mean_to += weight[i] * to[i];
    }
    if (used < 2 || !(weight_sum > 0.0)) break;
    mean_from /= weight_sum;
    mean_to /= weight_sum;
    double sum_cross = 0.0;
    double sum_dot = 0.0;
    for (std::size_t i = 0; i < from.size(); ++i) {
      if (weight[i] == 0.0) continue;
      const Eigen::Vector2d a = from[i] - mean_from;
      const Eigen::Vector2d b = to[i] - mean_to;
      sum_cross += weight[i] * (a.x() * b.y() - a.y() * b.x());
      sum_dot += weight[i] * a.dot(b);
    }
    const double previous_angle = fit.angle_rad;
    const Eigen::Vector2d previous_shift = fit.shift_m;
    fit.angle_rad = std::atan2(sum_cross, sum_dot);
    fit.shift_m = mean_to - Eigen::Rotation2Dd(fit.angle_rad) * mean_from;
    // The pairs with weight and their rms residual (to the motion they gave).
    const Eigen::Rotation2Dd refitted(fit.angle_rad);
    double sum_m2 = 0.0;
    for (std::size_t i = 0; i < from.size(); ++i) {
      if (weight[i] > 0.0) sum_m2 += (refitted * from[i] + fit.shift_m - to[i]).squaredNorm();
    }
    fit.inliers = used;
    fit.rms_m = std::sqrt(sum_m2 / used);
    if (std::abs(fit.angle_rad - previous_angle) < 1e-9 &&
        (fit.shift_m - previous_shift).norm() < 1e-9) {
      break;
    }
  }
  if (!std::isfinite(fit.angle_rad) || !fit.shift_m.allFinite()) {
    return FusionError::kNonFiniteResult;
  }
  return fit;
}

}  // namespace trigait::fusion
