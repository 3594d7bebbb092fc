#include "core/random.h"

#include <Random123/philox.h>

#include <Random123/boxmuller.hpp>
#include <cmath>

namespace trigait::core {
namespace {

// SplitMix64 (Steele, Lea, Flood 2014): expands one 64-bit seed into well-mixed state words.
std::uint64_t SplitMix64(std::uint64_t& state) {
  state += 0x9e3779b97f4a7c15ULL;
  std::uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t RotateLeft(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

// The stream key of (seed, name), as Rng::Derive seeds its generator.
std::uint64_t StreamKey(std::uint64_t seed, std::string_view stream_name) {
  std::uint64_t mixed = seed ^ RotateLeft(Fnv1a64(stream_name), 17);
  return SplitMix64(mixed);
}

}  // namespace

std::uint64_t Fnv1a64(std::string_view text, std::uint64_t hash) {
  for (const char c : text) {
    hash ^= static_cast<std::uint8_t>(c);
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

Rng::Rng(std::uint64_t seed) {
  std::uint64_t splitmix_state = seed;
  for (std::uint64_t& word : state_) word = SplitMix64(splitmix_state);
}

Rng Rng::Derive(std::uint64_t seed, std::string_view stream_name) {
  return Rng(seed ^ RotateLeft(Fnv1a64(stream_name), 17));
}

std::uint64_t Rng::NextU64() {
  // xoshiro256** step.
  const std::uint64_t result = RotateLeft(state_[1] * 5, 7) * 9;
  const std::uint64_t t = state_[1] << 17;
  state_[2] ^= state_[0];
  state_[3] ^= state_[1];
  state_[1] ^= state_[2];
  state_[0] ^= state_[3];
  state_[2] ^= t;
  state_[3] = RotateLeft(state_[3], 45);
  return result;
}

double Rng::Uniform01() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }

double Rng::Normal01() {
  if (has_spare_normal_) {
    has_spare_normal_ = false;
    return spare_normal_;
  }
  // Marsaglia polar method: a uniform point in the unit disc gives two independent normals.
  double u = 0.0;
  double v = 0.0;
  double s = 0.0;
  do {
    u = 2.0 * Uniform01() - 1.0;
    v = 2.0 * Uniform01() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double factor = std::sqrt(-2.0 * std::log(s) / s);
  spare_normal_ = v * factor;
  has_spare_normal_ = true;
  return u * factor;
}

CounterRng::CounterRng(std::uint64_t seed, std::string_view stream_name)
    : key_(StreamKey(seed, stream_name)) {}

CounterRng CounterRng::ForItem(std::uint64_t item) const { return CounterRng(key_, item); }

std::array<std::uint32_t, 4> CounterRng::Bits(std::uint32_t index, std::uint32_t lane) const {
  // Counter (index, lane, item low, item high), key (stream key low, high).
  const r123::Philox4x32::ctr_type counter = {
      {index, lane, static_cast<std::uint32_t>(item_), static_cast<std::uint32_t>(item_ >> 32)}};
  const r123::Philox4x32::key_type key = {
      {static_cast<std::uint32_t>(key_), static_cast<std::uint32_t>(key_ >> 32)}};
  const r123::Philox4x32::ctr_type words = r123::Philox4x32()(counter, key);
  return {words[0], words[1], words[2], words[3]};
}

std::array<CounterRng::NormalAndUniform, 2> CounterRng::DrawPair(std::uint32_t pair,
                                                                 std::uint32_t lane) const {
  const std::array<std::uint32_t, 4> words = Bits(pair, lane);
  const r123::float2 normals = r123::boxmuller(words[0], words[1]);
  // Uniforms open at both ends: (k + 0.5) / 2^32.
  return {NormalAndUniform{static_cast<double>(normals.x),
                           (static_cast<double>(words[2]) + 0.5) * 0x1.0p-32},
          NormalAndUniform{static_cast<double>(normals.y),
                           (static_cast<double>(words[3]) + 0.5) * 0x1.0p-32}};
}

CounterRng::NormalAndUniform CounterRng::Draw(std::uint32_t index, std::uint32_t lane) const {
  return DrawPair(index >> 1, lane)[index & 1U];
}

bool Rng::Bernoulli(double probability) {
  if (probability <= 0.0) return false;
  if (probability >= 1.0) return true;
  return Uniform01() < probability;
}

}  // namespace trigait::core
