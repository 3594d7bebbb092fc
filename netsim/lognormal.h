#pragma once
// The log-normal distribution netsim uses for link delays and timer wake-up latencies: always
// positive, right-skewed with a long tail, the usual shape of measured network and scheduling
// delays.
#include "core/random.h"

namespace trigait::netsim {

/// A log-normal distribution given by its mean and standard deviation (in any unit; samples
/// come out in the same unit). X = exp(mu + sigma * Z), Z ~ N(0, 1), with
///   sigma^2 = ln(1 + std^2 / mean^2),   mu = ln(mean) - sigma^2 / 2,
/// which gives E[X] = exp(mu + sigma^2/2) = mean and Var[X] = (exp(sigma^2) - 1) mean^2 = std^2
/// (standard log-normal moments, e.g. Johnson, Kotz & Balakrishnan, "Continuous Univariate
/// Distributions", vol. 1, ch. 14). Degenerate cases: std = 0 gives exactly `mean` and mean = 0
/// gives exactly 0, neither drawing from the generator.
class LogNormal {
 public:
  /// The constant 0.
  LogNormal() = default;
  /// Throws std::invalid_argument if mean or std is negative or not finite, or if std > 0 with
  /// mean = 0 (no log-normal has that).
  static LogNormal FromMeanStd(double mean, double stddev);

  /// One sample (>= 0) drawn from `rng`.
  double Sample(core::Rng& rng) const;

  double mean() const { return mean_; }
  double stddev() const { return stddev_; }
  /// mu and sigma of the underlying normal (0 for the degenerate cases).
  double mu() const { return mu_; }
  double sigma() const { return sigma_; }

 private:
  double mean_ = 0.0;
  double stddev_ = 0.0;
  double mu_ = 0.0;
  double sigma_ = 0.0;
};

}  // namespace trigait::netsim
