#include "fusion/tracking_filter.h"

#include <Eigen/Dense>

namespace trigait::fusion {

void TrackingFilter::Start(double time_s, const Eigen::Vector3d& fix, const Eigen::Matrix3d& R) {
  started_ = true;
  rejections_ = 0;
  time_s_ = time_s;
  p_ = fix;
  v_.setZero();
  P_pp_ = R;
  P_pv_.setZero();
  const double sd = config_.initial_velocity_sd_m_s;
  P_vv_ = sd * sd * Eigen::Matrix3d::Identity();
}

bool TrackingFilter::Update(double time_s, const Eigen::Vector3d& fix_W_m,
                            const Eigen::Matrix3d& fix_covariance_m2) {
  const double dt = time_s - time_s_;
  if (!started_ || dt < 0.0 || dt > config_.max_gap_s || rejections_ >= config_.max_rejections) {
    Start(time_s, fix_W_m, fix_covariance_m2);
    return true;
  }
  // Predict: p += v dt; P = F P F^T + Q (per 3x3 block, F = [[I, dt I], [0, I]]).
  const double q2 = config_.acceleration_sd_m_s2 * config_.acceleration_sd_m_s2;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d p = p_ + dt * v_;
  const Eigen::Matrix3d P_pp =
      P_pp_ + dt * (P_pv_ + P_pv_.transpose()) + dt * dt * P_vv_ + q2 * dt * dt * dt / 3.0 * I;
  const Eigen::Matrix3d P_pv = P_pv_ + dt * P_vv_ + q2 * dt * dt / 2.0 * I;
  const Eigen::Matrix3d P_vv = P_vv_ + q2 * dt * I;
  // Gate the fix on its innovation.
  const Eigen::Vector3d y = fix_W_m - p;
  const Eigen::Matrix3d S = P_pp + fix_covariance_m2;
  // S must be positive definite: by Sylvester's criterion (S is symmetric), its leading
  // minors positive; S^-1 by cofactors (Eigen's closed form for 3x3).
  const double minor1 = S(0, 0);
  const double minor2 = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);
  const double minor3 = S.determinant();
  if (!(minor1 > 0.0) || !(minor2 > 0.0) || !(minor3 > 0.0)) {
    ++rejections_;
    return false;
  }
  const Eigen::Matrix3d S_inv = S.inverse();
  if (y.dot(S_inv * y) > config_.gate_chi2) {
    ++rejections_;
    return false;
  }
  rejections_ = 0;
  // Update: K_p = P_pp S^-1, K_v = P_pv^T S^-1.
  const Eigen::Matrix3d K_p = P_pp * S_inv;
  const Eigen::Matrix3d K_v = P_pv.transpose() * S_inv;
  p_ = p + K_p * y;
  v_ = v_ + K_v * y;
  P_pp_ = P_pp - K_p * P_pp;
  P_pv_ = P_pv - K_p * P_pv;
  P_vv_ = P_vv - K_v * P_pv;
  // Keep the blocks symmetric against rounding (eval: A = A + A^T would alias in Eigen).
  P_pp_ = (0.5 * (P_pp_ + P_pp_.transpose())).eval();
  P_vv_ = (0.5 * (P_vv_ + P_vv_.transpose())).eval();
  time_s_ = time_s;
  return true;
}

}  // namespace trigait::fusion
