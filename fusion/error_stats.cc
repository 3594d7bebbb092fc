#include "fusion/error_stats.h"

#include <algorithm>
#include <cmath>

namespace trigait::fusion {

void ErrorStats::Add(const Eigen::Vector3d& estimate, const Eigen::Vector3d& truth) {
  const Eigen::Vector3d error = estimate - truth;
  if (!estimate.allFinite() || !truth.allFinite() || !error.allFinite()) {
    ++rejected_count_;
    return;
  }
  // Welford's update of the per-axis mean and sum of squared deviations.
  ++count_;
  const double n = static_cast<double>(count_);
  const Eigen::Vector3d delta = error - mean_;
  mean_ += delta / n;
  m2_ += delta.cwiseProduct(error - mean_);
  // Running mean of the squared norm, for the RMSE; the largest squared norm (its square root,
  // the largest error, is taken when asked: sqrt is monotonic and correctly rounded).
  const double squared_norm = error.squaredNorm();
  mean_squared_norm_ += (squared_norm - mean_squared_norm_) / n;
  max_squared_norm_ = std::max(max_squared_norm_, squared_norm);
}

double ErrorStats::rmse() const {
  if (count_ == 0) return 0.0;
  return std::sqrt(std::max(mean_squared_norm_, 0.0));
}

Eigen::Vector3d ErrorStats::stddev() const {
  if (count_ == 0) return Eigen::Vector3d::Zero();
  // M2 >= 0 mathematically; clamp rounding before the square root.
  const Eigen::Vector3d variance = (m2_ / static_cast<double>(count_)).cwiseMax(0.0);
  return variance.cwiseSqrt();
}

double Percentile(std::vector<double> values, double pct) {
  // Drop NaNs (they have no rank), then sort.
  std::erase_if(values, [](double v) { return std::isnan(v); });
  if (values.empty()) return 0.0;
  if (std::isnan(pct)) pct = 0.0;
  pct = std::clamp(pct, 0.0, 100.0);
  std::sort(values.begin(), values.end());

  // Linear interpolation between the two closest ranks.
  const double position = pct / 100.0 * static_cast<double>(values.size() - 1);
  const auto lower_index = static_cast<std::size_t>(std::floor(position));
  const std::size_t upper_index = std::min(lower_index + 1, values.size() - 1);
  const double fraction = position - static_cast<double>(lower_index);
  const double lower = values[lower_index];
  const double upper = values[upper_index];
  // Equal neighbours, an exact rank or an infinite neighbour: no arithmetic (inf - inf is NaN).
  if (fraction == 0.0 || lower == upper || std::isinf(lower)) return lower;
  if (std::isinf(upper)) return upper;
  return lower + (upper - lower) * fraction;
}

}  // namespace trigait::fusion
