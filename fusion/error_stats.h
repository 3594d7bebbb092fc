#pragma once
// Error metrics of estimated positions against ground truth: RMSE of the 3D error, per-axis bias
// and standard deviation (the paper's Table III reports per-axis standard deviations), and
// percentiles.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <vector>

namespace trigait::fusion {

/// Accumulates errors e = estimate - truth, one pair at a time, with Welford's update (Welford
/// 1962; Knuth TAOCP vol. 2, 4.2.2): mean_n = mean_{n-1} + (e - mean_{n-1}) / n,
/// M2_n = M2_{n-1} + (e - mean_{n-1}) (e - mean_n), which stays accurate when the errors are
/// small against their mean. Every statistic is 0 while empty; none is ever NaN. Units are the
/// inputs' (metres in this project). Not thread-safe.
class ErrorStats {
 public:
  /// Adds one estimate and its true value. A pair with a NaN or infinite component is not
  /// added; it is counted in rejected_count().
  void Add(const Eigen::Vector3d& estimate, const Eigen::Vector3d& truth);

  /// The number of pairs added (rejected ones not included).
  std::int64_t count() const { return count_; }
  /// The number of pairs rejected for non-finite components.
  std::int64_t rejected_count() const { return rejected_count_; }
  /// Root mean square of the error norm |estimate - truth|.
  double rmse() const;
  /// Mean of estimate - truth, per axis.
  Eigen::Vector3d bias() const { return mean_; }
  /// Population standard deviation of estimate - truth, per axis (sqrt(M2 / n)).
  Eigen::Vector3d stddev() const;
  /// The largest error norm seen.
  double max_error() const { return std::sqrt(max_squared_norm_); }

 private:
  std::int64_t count_ = 0;
  std::int64_t rejected_count_ = 0;
  Eigen::Vector3d mean_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d m2_ = Eigen::Vector3d::Zero();
  double mean_squared_norm_ = 0.0;
  double max_squared_norm_ = 0.0;
};

/// The `pct` percentile (0..100, clamped; NaN counts as 0) of `values` by linear interpolation
/// between the closest ranks (position pct / 100 * (n - 1) in the sorted values; NumPy's default).
/// NaN values are ignored; returns 0 when no value is left.
double Percentile(std::vector<double> values, double pct);

}  // namespace trigait::fusion
