#include "fusion/rigid_fit.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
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
                                std::span<const Eigen::Vector2d> to, const RansacConfig& config) {
  if (from.size() != to.size() || from.size() < 2) return FusionError::kTooFewViews;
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

  // Refit on the inliers by Umeyama's closed form, twice.
  RigidFit2D fit;
  fit.angle_rad = best_angle;
  fit.shift_m = best_shift;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> inliers;
    inliers_of(fit.angle_rad, fit.shift_m, &inliers);
    if (inliers.size() < 2) break;
    // Umeyama's solution in 2D: with the centred pairs a' = a - mean(a), b' = b - mean(b),
    // the rotation maximising sum b'^T R a' has angle atan2(sum a' x b', sum a' . b'), and
    // t = mean(b) - R mean(a).
    Eigen::Vector2d mean_from = Eigen::Vector2d::Zero();
    Eigen::Vector2d mean_to = Eigen::Vector2d::Zero();
    for (const int k : inliers) {
      mean_from += from[static_cast<std::size_t>(k)];
      mean_to += to[static_cast<std::size_t>(k)];
    }
    mean_from /= static_cast<double>(inliers.size());
    mean_to /= static_cast<double>(inliers.size());
    double sum_cross = 0.0;
    double sum_dot = 0.0;
    for (const int k : inliers) {
      const Eigen::Vector2d a = from[static_cast<std::size_t>(k)] - mean_from;
      const Eigen::Vector2d b = to[static_cast<std::size_t>(k)] - mean_to;
      sum_cross += a.x() * b.y() - a.y() * b.x();
      sum_dot += a.dot(b);
    }
    fit.angle_rad = std::atan2(sum_cross, sum_dot);
    fit.shift_m = mean_to - Eigen::Rotation2Dd(fit.angle_rad) * mean_from;
    fit.inliers = static_cast<int>(inliers.size());
    const Eigen::Rotation2Dd rotation(fit.angle_rad);
    double sum_m2 = 0.0;
    for (const int k : inliers) {
      const auto index = static_cast<std::size_t>(k);
      sum_m2 += (rotation * from[index] + fit.shift_m - to[index]).squaredNorm();
    }
    fit.rms_m = std::sqrt(sum_m2 / static_cast<double>(inliers.size()));
  }
  if (!std::isfinite(fit.angle_rad) || !fit.shift_m.allFinite()) {
    return FusionError::kNonFiniteResult;
  }
  return fit;
}

}  // namespace trigait::fusion
