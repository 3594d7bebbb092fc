#include "fusion/quantile_sketch.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace trigait::fusion {

QuantileSketch::QuantileSketch(double relative_accuracy, double min_value)
    : relative_accuracy_(relative_accuracy), min_value_(min_value) {
  if (!(relative_accuracy > 0.0 && relative_accuracy < 0.5) ||
      !(min_value > 0.0 && std::isfinite(min_value))) {
    throw std::invalid_argument(
        "QuantileSketch: needs 0 < relative_accuracy < 0.5 and "
        "0 < min_value < inf, got " +
        std::to_string(relative_accuracy) + " and " + std::to_string(min_value));
  }
  log_gamma_ = std::log((1.0 + relative_accuracy) / (1.0 - relative_accuracy));
}

void QuantileSketch::Add(double value) {
  if (!std::isfinite(value) || value < 0.0) {
    ++rejected_count_;
    return;
  }
  // The exact extremes, then the bucket count.
  min_ = count_ == 0 ? value : std::min(min_, value);
  max_ = count_ == 0 ? value : std::max(max_, value);
  ++count_;
  if (value < min_value_) {
    ++zero_count_;
    return;
  }
  ++buckets_[static_cast<int>(std::ceil(std::log(value) / log_gamma_))];
}

double QuantileSketch::ValueAtRank(std::int64_t rank) const {
  // The extremes are known exactly.
  if (rank <= 0) return min_;
  if (rank >= count_ - 1) return max_;
  if (rank < zero_count_) return std::clamp(0.0, min_, max_);
  // Walk the buckets in ascending order to the one holding this rank.
  std::int64_t below = zero_count_;
  for (const auto& [index, bucket_count] : buckets_) {
    if (rank < below + bucket_count) {
      const double gamma_i = std::exp(log_gamma_ * index);
      const double gamma = std::exp(log_gamma_);
      return std::clamp(2.0 * gamma_i / (gamma + 1.0), min_, max_);
    }
    below += bucket_count;
  }
  return max_;
}

double QuantileSketch::Percentile(double pct) const {
  if (count_ == 0) return 0.0;
  if (std::isnan(pct)) pct = 0.0;
  pct = std::clamp(pct, 0.0, 100.0);
  // Linear interpolation between the two closest ranks, as fusion::Percentile.
  const double position = pct / 100.0 * static_cast<double>(count_ - 1);
  const auto lower_rank = static_cast<std::int64_t>(std::floor(position));
  const std::int64_t upper_rank = std::min(lower_rank + 1, count_ - 1);
  const double fraction = position - static_cast<double>(lower_rank);
  const double lower = ValueAtRank(lower_rank);
  if (fraction == 0.0) return lower;
  const double upper = ValueAtRank(upper_rank);
  return lower + (upper - lower) * fraction;
}

}  // namespace trigait::fusion
