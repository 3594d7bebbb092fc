#include "fusion/expected.h"

namespace trigait::fusion {

std::string_view FusionErrorName(FusionError error) {
  switch (error) {
    case FusionError::kInvalidReading:
      return "invalid_reading";
    case FusionError::kNonFiniteInput:
      return "non_finite_input";
    case FusionError::kDegenerateGeometry:
      return "degenerate_geometry";
    case FusionError::kNegativeRadicand:
      return "negative_radicand";
    case FusionError::kNonFiniteResult:
      return "non_finite_result";
    case FusionError::kTooFewViews:
      return "too_few_views";
    case FusionError::kInconsistentViews:
      return "inconsistent_views";
    case FusionError::kNoConvergence:
      return "no_convergence";
  }
  return "unknown";
}

}  // namespace trigait::fusion
