#pragma once
// Deterministic randomness. One seed per scenario; every random component takes its own named
// stream derived from it (Rng::Derive), so adding a component never shifts another's numbers.
// Standard-library distributions differ between implementations, so the samplers are here.
#include <cstdint>
#include <string_view>

namespace trigait::core {

/// xoshiro256** (Blackman and Vigna, 2018), seeded through SplitMix64. Not thread-safe: one
/// generator per component.
class Rng {
 public:
  /// A generator whose whole sequence is fixed by `seed`.
  explicit Rng(std::uint64_t seed);

  /// A generator for the component `stream_name` of the run seeded with `seed`: the same
  /// (seed, name) always gives the same sequence, different names independent ones.
  static Rng Derive(std::uint64_t seed, std::string_view stream_name);

  /// The next raw 64-bit output.
  std::uint64_t NextU64();
  /// Uniform in [0, 1), 53 random bits.
  double Uniform01();
  /// Uniform in [low, high).
  double Uniform(double low, double high) { return low + (high - low) * Uniform01(); }
  /// Standard normal N(0, 1) by the Marsaglia polar method.
  double Normal01();
  /// Normal with mean `mean` and standard deviation `stddev`.
  double Normal(double mean, double stddev) { return mean + stddev * Normal01(); }
  /// True with probability `probability` (clamped to [0, 1]).
  bool Bernoulli(double probability);

 private:
  std::uint64_t state_[4];
  bool has_spare_normal_ = false;
  double spare_normal_ = 0.0;
};

/// FNV-1a 64-bit hash of `text` (used to name random streams and to hash traces).
std::uint64_t Fnv1a64(std::string_view text, std::uint64_t hash = 0xcbf29ce484222325ULL);

}  // namespace trigait::core
