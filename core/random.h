#pragma once
// Deterministic randomness. One seed per scenario; every random component takes its own named
// stream derived from it (Rng::Derive), so adding a component never shifts another's numbers.
// Standard-library distributions differ between implementations, so the samplers are here.
#include <array>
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

/// A counter-based generator: Random123's Philox4x32-10 (Salmon, Moraes, Dror, Shaw, "Parallel
/// random numbers: as easy as 1, 2, 3", SC 2011; Debian's librandom123-dev). Draw `index` of item
/// `item` of a stream is a pure function of (seed, stream name, item, index): a pixel's noise does
/// not depend on which other pixels were drawn, in which order, or on which thread. Stateless,
/// so safe to share between threads.
class CounterRng {
 public:
  /// The items of the stream `stream_name` of the run seeded with `seed` (named as Rng::Derive).
  CounterRng(std::uint64_t seed, std::string_view stream_name);
  /// The draws of item `item` (e.g. a frame) of the same stream.
  CounterRng ForItem(std::uint64_t item) const;
  /// The generator with Philox key (key low word, key high word) = `key`: Bits(index, lane)
  /// is Philox4x32-10 of the counter (index, lane, item low word, item high word).
  static CounterRng FromKey(std::uint64_t key, std::uint64_t item) { return {key, item}; }

  /// Four independent uniform 32-bit words: draw `index` of this item, on lane `lane`.
  std::array<std::uint32_t, 4> Bits(std::uint32_t index, std::uint32_t lane = 0) const;
  /// A standard normal and a uniform in (0, 1) of draw `index`. Draws come in pairs from one
  /// Philox call: draws 2m and 2m + 1 take the two normals of Box-Muller on words 0 and 1 of
  /// Bits(m, lane) (Random123's boxmuller, float precision) and the uniforms of words 2 and 3.
  struct NormalAndUniform {
    double normal = 0.0;
    double uniform = 0.0;
  };
  NormalAndUniform Draw(std::uint32_t index, std::uint32_t lane = 0) const;
  /// Draws 2m and 2m + 1 at once (one Philox call, one Box-Muller): what Draw gives them.
  std::array<NormalAndUniform, 2> DrawPair(std::uint32_t pair, std::uint32_t lane = 0) const;

 private:
  CounterRng(std::uint64_t key, std::uint64_t item) : key_(key), item_(item) {}
  std::uint64_t key_ = 0;
  std::uint64_t item_ = 0;
};

/// FNV-1a 64-bit hash of `text` (used to name random streams and to hash traces).
std::uint64_t Fnv1a64(std::string_view text, std::uint64_t hash = 0xcbf29ce484222325ULL);

}  // namespace trigait::core
