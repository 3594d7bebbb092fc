#include "netsim/lognormal.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace trigait::netsim {

LogNormal LogNormal::FromMeanStd(double mean, double stddev) {
  // Reject what has no log-normal.
  if (!std::isfinite(mean) || mean < 0.0) {
    throw std::invalid_argument("netsim::LogNormal: mean must be finite and >= 0, got " +
                                std::to_string(mean));
  }
  if (!std::isfinite(stddev) || stddev < 0.0) {
    throw std::invalid_argument("netsim::LogNormal: std must be finite and >= 0, got " +
                                std::to_string(stddev));
  }
  if (mean == 0.0 && stddev > 0.0) {
    throw std::invalid_argument("netsim::LogNormal: std > 0 needs a mean > 0");
  }
  LogNormal distribution;
  distribution.mean_ = mean;
  distribution.stddev_ = stddev;
  // Moment matching: sigma^2 = ln(1 + std^2/mean^2), mu = ln(mean) - sigma^2/2.
  if (mean > 0.0 && stddev > 0.0) {
    const double ratio = stddev / mean;
    const double sigma_squared = std::log1p(ratio * ratio);
    distribution.sigma_ = std::sqrt(sigma_squared);
    distribution.mu_ = std::log(mean) - 0.5 * sigma_squared;
  }
  return distribution;
}

double LogNormal::Sample(core::Rng& rng) const {
  if (sigma_ == 0.0) return mean_;
  return std::exp(mu_ + sigma_ * rng.Normal01());
}

}  // namespace trigait::netsim
