#pragma once
// A causal per-joint tracking filter (docs/fusion.md): a constant-velocity Kalman filter on the
// joint's 3D position, fed the multi-view fixes with their covariances. State s = (p, v) in W;
// between two fixes dt apart, p' = p + v dt, v' = v, with white acceleration noise of spectral
// density q^2 (m^2/s^3) per axis, i.e. the process covariance per axis
//   Q = q^2 [[dt^3/3, dt^2/2], [dt^2/2, dt]]   (the continuous white-noise acceleration model).
// A fix z with covariance R updates the position: innovation y = z - p, S = P_pp + R,
// K = P_:p S^-1. Gating: a fix whose innovation's Mahalanobis distance squared y^T S^-1 y is over
// the 3-dof chi-square gate is not used; after max_rejections such fixes in a row the filter
// restarts at the next fix (the joint moved in a way the model does not allow, e.g. a lost
// body came back elsewhere). A gap longer than max_gap_s restarts it too.
#include <Eigen/Core>


namespace trigait::fusion {

struct TrackingFilterConfig {
  double acceleration_sd_m_s2 = 2.0;  ///< q: white acceleration, per axis (measured choice)
  double gate_chi2 = 16.27;            ///< 3 dof, 0.999
  int max_rejections = 3;              ///< rejected fixes in a row before a restart
  double max_gap_s = 0.5;              ///< a longer gap between fixes restarts the filter
  double initial_velocity_sd_m_s = 2.0;  ///< the velocity's sd at a (re)start
};

class TrackingFilter {
 public:
  explicit TrackingFilter(TrackingFilterConfig config = {}) : config_(config) {}

  /// Feeds a fix taken at `time_s` (seconds, any origin) (not before the previous one's); returns whether it was
  /// used (false: gated out). The first fix, or one after a restart, starts the filter.
  bool Update(double time_s, const Eigen::Vector3d& fix_W_m,
              const Eigen::Matrix3d& fix_covariance_m2);

  bool started() const { return started_; }
  /// The position predicted to `time_s` from the last update (p + v (t - t_last)): the filter's
  /// answer at any instant, also after a fix was gated out.
  Eigen::Vector3d PositionAt(double time_s) const { return p_ + (time_s - time_s_) * v_; }
  /// The filtered position and velocity at the last update.
  const Eigen::Vector3d& position_W_m() const { return p_; }
  const Eigen::Vector3d& velocity_W_m_s() const { return v_; }
  const Eigen::Matrix3d& position_covariance_m2() const { return P_pp_; }
  /// The time of the last update (0 before the first).
  double time_s() const { return time_s_; }

 private:
  void Start(double time_s, const Eigen::Vector3d& fix, const Eigen::Matrix3d& R);

  TrackingFilterConfig config_;
  bool started_ = false;
  int rejections_ = 0;
  double time_s_ = 0;
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_ = Eigen::Vector3d::Zero();
  // The state's covariance in 3x3 blocks: position, position-velocity, velocity.
  Eigen::Matrix3d P_pp_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d P_pv_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d P_vv_ = Eigen::Matrix3d::Zero();
};

}  // namespace trigait::fusion
