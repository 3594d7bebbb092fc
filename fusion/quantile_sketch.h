#pragma once
// Percentiles of a stream of non-negative values in bounded memory, with a relative-error
// guarantee: a log-bucketed histogram (DDSketch: Masson, Rim and Lee, "DDSketch: A fast and
// fully-mergeable quantile sketch with relative-error guarantees", PVLDB 12(12), 2019).
//   gamma = (1 + a) / (1 - a);  a value x >= min_value goes to bucket i = ceil(log_gamma(x));
//   bucket i holds (gamma^(i-1), gamma^i], and its representative 2 gamma^i / (gamma + 1) is
//   within relative error a of every value in it.
// Values below min_value count as 0. Memory: one counter per bucket in use, at most
// log_gamma(largest / min_value) + 1 of them whatever the number of values (a = 1e-3 over
// 1 ns to 1 s: about 10,400), against 8 bytes per value for exact percentiles.
#include <cstdint>
#include <map>

namespace trigait::fusion {

/// A quantile sketch. Not thread-safe.
class QuantileSketch {
 public:
  /// `relative_accuracy` a in (0, 0.5), `min_value` > 0 (in the values' unit). Throws
  /// std::invalid_argument otherwise.
  explicit QuantileSketch(double relative_accuracy = 1e-3, double min_value = 1e-9);

  /// Adds one value. NaN, infinite and negative values are not added: they are counted in
  /// rejected_count().
  void Add(double value);

  /// The number of values added.
  std::int64_t count() const { return count_; }
  std::int64_t rejected_count() const { return rejected_count_; }
  /// The smallest and the largest value added, exactly (0 while empty).
  double min() const { return count_ == 0 ? 0.0 : min_; }
  double max() const { return count_ == 0 ? 0.0 : max_; }
  /// The `pct` percentile (0..100, clamped; NaN counts as 0) by fusion::Percentile's rule
  /// (linear interpolation between the closest ranks, position pct / 100 * (n - 1)), each rank's
  /// value being its bucket's representative clamped to [min(), max()] (the lowest rank is
  /// min() and the highest max(), exactly). Within relative_accuracy of the exact percentile of
  /// the same values. 0 while empty.
  double Percentile(double pct) const;
  /// The number of buckets in use (the memory the sketch holds).
  std::size_t bucket_count() const { return buckets_.size(); }

 private:
  // The value standing for the values of rank `rank` (0-based, < count_).
  double ValueAtRank(std::int64_t rank) const;

  double relative_accuracy_;
  double min_value_;
  double log_gamma_;
  std::int64_t count_ = 0;
  std::int64_t rejected_count_ = 0;
  std::int64_t zero_count_ = 0;  // values below min_value_
  double min_ = 0.0;
  double max_ = 0.0;
  std::map<int, std::int64_t> buckets_;  // bucket index -> count
};

}  // namespace trigait::fusion
