#include "fusion/least_squares.h"

#include <Eigen/Dense>
#include <cmath>
#include <vector>

namespace trigait::fusion {
namespace {

// The inputs' failures common to both functions.
Expected<bool> CheckObservations(std::span<const RangeObservation> observations) {
  if (observations.size() < 3) return FusionError::kTooFewViews;
  for (const RangeObservation& o : observations) {
    if (!o.sensor_W_m.allFinite() || !std::isfinite(o.range_m) || !std::isfinite(o.sigma_m)) {
      return FusionError::kNonFiniteInput;
    }
    if (!(o.range_m > 0.0) || !(o.sigma_m > 0.0)) return FusionError::kInvalidReading;
  }
  return true;
}

}  // namespace

RangeStartBasis MakeRangeStartBasis(std::span<const Eigen::Vector3d> sensors_W_m) {
  RangeStartBasis basis;
  if (sensors_W_m.size() < 2) return basis;
  for (const Eigen::Vector3d& s : sensors_W_m) {
    if (!s.allFinite()) return basis;
  }
  // The normal matrix of the linear system (fixed size: A^T A accumulated).
  const Eigen::Vector3d& s1 = sensors_W_m[0];
  Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
  for (std::size_t i = 1; i < sensors_W_m.size(); ++i) {
    const Eigen::Vector3d row = 2.0 * (sensors_W_m[i] - s1);
    AtA += row * row.transpose();
  }
  // Its eigenvalues are A's squared singular values (ascending): the determined directions are
  // those above 1e-12 of the largest (singular values above 1e-6 of the largest; rounding leaves
  // about 1e-16 in a direction A does not determine).
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(AtA);
  basis.eigenvalues = eigen.eigenvalues();
  basis.eigenvectors = eigen.eigenvectors();
  for (int i = 0; i < 3; ++i) {
    basis.rank += basis.eigenvalues(i) > 1e-12 * basis.eigenvalues(2) ? 1 : 0;
  }
  return basis;
}

Expected<Eigen::Vector3d> RangeStart(std::span<const RangeObservation> observations,
                                     const Eigen::Vector3d& side_hint_W_m) {
  if (const auto ok = CheckObservations(observations); !ok) return ok.error();
  std::vector<Eigen::Vector3d> positions;
  positions.reserve(observations.size());
  for (const RangeObservation& o : observations) positions.push_back(o.sensor_W_m);
  return RangeStart(observations, side_hint_W_m, MakeRangeStartBasis(positions));
}

Expected<Eigen::Vector3d> RangeStart(std::span<const RangeObservation> observations,
                                     const Eigen::Vector3d& side_hint_W_m,
                                     const RangeStartBasis& basis) {
  if (const auto ok = CheckObservations(observations); !ok) return ok.error();
  if (!side_hint_W_m.allFinite()) return FusionError::kNonFiniteInput;
  // The right-hand side A^T b of the normal equations.
  const Eigen::Vector3d& s1 = observations[0].sensor_W_m;
  const double r1 = observations[0].range_m;
  Eigen::Vector3d Atb = Eigen::Vector3d::Zero();
  for (std::size_t i = 1; i < observations.size(); ++i) {
    const Eigen::Vector3d& s = observations[i].sensor_W_m;
    const double r = observations[i].range_m;
    const Eigen::Vector3d row = 2.0 * (s - s1);
    Atb += row * (r1 * r1 - r * r + s.squaredNorm() - s1.squaredNorm());
  }
  const Eigen::Vector3d& lambda = basis.eigenvalues;
  const Eigen::Matrix3d& V = basis.eigenvectors;
  const int rank = basis.rank;
  if (rank < 2) return FusionError::kDegenerateGeometry;
  // The minimum-norm least-squares solution over the determined directions.
  Eigen::Vector3d x0 = Eigen::Vector3d::Zero();
  for (int i = 3 - rank; i < 3; ++i) x0 += (V.col(i).dot(Atb) / lambda(i)) * V.col(i);
  if (rank == 3) return x0;
  // One free direction n: x = x0 + t n with |x - s1| = r1: t^2 + 2 t n.(x0 - s1) + |x0 - s1|^2
  // - r1^2 = 0; the root on the hint's side (the closest point if the sphere is not reached).
  const Eigen::Vector3d normal = V.col(0);
  // x0 onto the sensors' plane (the minimum-norm solution has no component along n), so that
  // the hint's side is the side of that plane.
  x0 += normal.dot(s1 - x0) * normal;
  const Eigen::Vector3d offset = x0 - s1;
  const double half_b = normal.dot(offset);
  const double c = offset.squaredNorm() - r1 * r1;
  const double discriminant = half_b * half_b - c;
  const double root = discriminant > 0.0 ? std::sqrt(discriminant) : 0.0;
  const double side = normal.dot(side_hint_W_m - x0) >= 0.0 ? 1.0 : -1.0;
  return Eigen::Vector3d(x0 + (-half_b + side * root) * normal);
}

Expected<RangeFix> LeastSquaresRanges(std::span<const RangeObservation> observations,
                                      const Eigen::Vector3d& start_W_m,
                                      const LeastSquaresConfig& config) {
  if (const auto ok = CheckObservations(observations); !ok) return ok.error();
  if (!start_W_m.allFinite()) return FusionError::kNonFiniteInput;
  Eigen::Vector3d x = start_W_m;
  Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
  for (int iteration = 1; iteration <= config.max_iterations; ++iteration) {
    JtJ.setZero();
    Eigen::Vector3d Jte = Eigen::Vector3d::Zero();
    for (const RangeObservation& o : observations) {
      const Eigen::Vector3d to_point = x - o.sensor_W_m;
      const double distance = to_point.norm();
      if (!(distance > 0.0)) return FusionError::kDegenerateGeometry;
      const Eigen::Vector3d J = to_point / (distance * o.sigma_m);
      const double e = (distance - o.range_m) / o.sigma_m;
      JtJ += J * J.transpose();
      Jte += J * e;
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(JtJ);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) {
      return FusionError::kDegenerateGeometry;
    }
    const Eigen::Vector3d step = ldlt.solve(-Jte);
    if (!step.allFinite()) return FusionError::kDegenerateGeometry;
    x += step;
    if (step.norm() < config.tolerance_m) {
      // Conditioning at the solution, from the symmetric matrix's eigenvalues (once: it costs
      // more than a step), in closed form (Eigen's computeDirect: its absolute error, a few
      // 1e-16 of the largest eigenvalue, is far below the 1e-10 ratio tested; the iterative
      // solver was 4 % of a render-free run).
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
      eigen.computeDirect(JtJ, Eigen::EigenvaluesOnly);
      const Eigen::Vector3d lambda = eigen.eigenvalues();
      if (!(lambda(0) > config.min_conditioning * lambda(2))) {
        return FusionError::kDegenerateGeometry;
      }
      RangeFix fix;
      fix.p_W_m = x;
      fix.covariance_m2 = JtJ.inverse();
      fix.iterations = iteration;
      double sum = 0.0;
      for (const RangeObservation& o : observations) {
        const double residual = (x - o.sensor_W_m).norm() - o.range_m;
        sum += residual * residual;
      }
      fix.rms_residual_m = std::sqrt(sum / static_cast<double>(observations.size()));
      return fix;
    }
  }
  return FusionError::kNoConvergence;
}

}  // namespace trigait::fusion
