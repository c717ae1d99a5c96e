// Seeded, portable random numbers for the event emulator.
//
// Two kinds are used:
// - Counter-based draws: a value is a pure function of (seed, stream, a, b), computed by hashing
//   the four words with the SplitMix64 finaliser (Steele, Lea & Flood, "Fast splittable
//   pseudorandom number generators", OOPSLA 2014). Per-pixel parameters (thresholds, noise rates,
//   hot pixels) and per-event latency jitter are drawn this way, so they do not depend on the order
//   in which pixels are visited: the sparse and the dense emulator see the same pixels for the same
//   seed, and simulating a region gives the same pixels as simulating the whole array.
// - A sequential generator (SplitMix64 stream) for the array-wide noise process, whose draws are
//   consumed in time order.
// Nothing here has global state; the same seed always gives the same numbers.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace evlink::sim::emulator {

/// SplitMix64 finaliser: a bijective 64-bit mix with full avalanche.
[[nodiscard]] constexpr std::uint64_t mix64(std::uint64_t z) noexcept {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Hash of (seed, stream, a, b) to 64 random bits.
[[nodiscard]] constexpr std::uint64_t hash64(std::uint64_t seed, std::uint64_t stream, std::uint64_t a,
                                             std::uint64_t b = 0) noexcept {
  std::uint64_t h = mix64(seed + 0x9e3779b97f4a7c15ULL * (stream + 1));
  h = mix64(h ^ (a + 0x632be59bd9b4e019ULL));
  return mix64(h ^ (b + 0xd1b54a32d192ed03ULL));
}

/// 64 random bits → uniform double in the open interval (0, 1).
[[nodiscard]] constexpr double to_unit_open(std::uint64_t bits) noexcept {
  return (static_cast<double>(bits >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

/// Uniform (0, 1) as a function of (seed, stream, a, b).
[[nodiscard]] inline double hash_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t a,
                                         std::uint64_t b = 0) noexcept {
  return to_unit_open(hash64(seed, stream, a, b));
}

/// Standard normal as a function of (seed, stream, a, b) (Box–Muller on two hashed uniforms).
[[nodiscard]] inline double hash_normal(std::uint64_t seed, std::uint64_t stream, std::uint64_t a,
                                        std::uint64_t b = 0) noexcept {
  const std::uint64_t h1 = hash64(seed, stream, a, b);
  const double u1 = to_unit_open(h1);
  const double u2 = to_unit_open(mix64(h1 ^ 0x5851f42d4c957f2dULL));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

/// Sequential SplitMix64 generator (Steele et al. 2014): fast, 64-bit state, seeded.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) noexcept : state_(seed) {}
  std::uint64_t next() noexcept {
    state_ += 0x9e3779b97f4a7c15ULL;
    return mix64(state_);
  }
  /// Uniform in (0, 1).
  double uniform() noexcept { return to_unit_open(next()); }
  /// Exponential with unit mean.
  double exponential() noexcept { return -std::log(uniform()); }

 private:
  std::uint64_t state_;
};

}  // namespace evlink::sim::emulator
