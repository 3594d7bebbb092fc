#pragma once
// A value or a typed failure, for math that can have no answer (C++20 has no std::expected).
#include <cassert>
#include <string_view>
#include <utility>
#include <variant>

namespace trigait::fusion {

/// Why a fusion computation has no answer.
enum class FusionError {
  kInvalidReading,      ///< D <= 0, |theta| >= 90 deg, or a range <= 0.
  kNonFiniteInput,      ///< NaN or infinity among the inputs.
  kDegenerateGeometry,  ///< Coincident or collinear sensors (the triangle has no area).
  kNegativeRadicand,    ///< The spheres do not meet: r1^2 - x^2 - y^2 < 0.
  kNonFiniteResult,     ///< The computation overflowed (a result would be infinite or NaN).
  kTooFewViews,         ///< Fewer measurements than the method needs.
  kInconsistentViews,   ///< The views disagree beyond the consistency gate, even after gating.
  kNoConvergence,       ///< An iterative solver did not converge.
};

/// Every FusionError, for listings (the results' schema).
inline constexpr FusionError kAllFusionErrors[] = {
    FusionError::kInvalidReading, FusionError::kNonFiniteInput, FusionError::kDegenerateGeometry,
    FusionError::kNegativeRadicand, FusionError::kNonFiniteResult, FusionError::kTooFewViews,
    FusionError::kInconsistentViews, FusionError::kNoConvergence};

/// The name of an error, for logs and results ("negative_radicand").
std::string_view FusionErrorName(FusionError error);

/// Either a T or a FusionError. Callers must check has_value() before value().
template <class T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : storage_(std::move(value)) {}  // NOLINT: implicit by design
  Expected(FusionError error) : storage_(error) {}   // NOLINT: implicit by design
  bool has_value() const { return std::holds_alternative<T>(storage_); }
  explicit operator bool() const { return has_value(); }
  const T& value() const {
    assert(has_value());
    return std::get<T>(storage_);
  }
  FusionError error() const {
    assert(!has_value());
    return std::get<FusionError>(storage_);
  }

 private:
  std::variant<T, FusionError> storage_;
};

}  // namespace trigait::fusion
