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

/// ln(k!) (Stirling's series with four terms from k = 16 on, < 10⁻¹³ off; a table below).
[[nodiscard]] inline double log_factorial(std::uint64_t k) noexcept {
  constexpr double kTable[16] = {0.0, 0.0, 0.69314718055994531, 1.7917594692280550, 3.1780538303479458,
                                 4.7874917427820460, 6.5792512120101010, 8.5251613610654143, 10.604602902745251,
                                 12.801827480081469, 15.104412573075516, 17.502307845873887, 19.987214495661886,
                                 22.552163853123421, 25.191221182738683, 27.899271383840894};
  if (k < 16) return kTable[k];
  const double n = static_cast<double>(k) + 1.0;  // ln Γ(n)
  const double r = 1.0 / n;
  const double r2 = r * r;
  return (n - 0.5) * std::log(n) - n + 0.91893853320467274 +
         r * (1.0 / 12.0 - r2 * (1.0 / 360.0 - r2 * (1.0 / 1260.0 - r2 / 1680.0)));
}

/// A Poisson variate of the given mean (≥ 0): by multiplying uniforms below a mean of 10, by
/// Hörmann's transformed rejection with squeeze (PTRS; W. Hörmann, "The transformed rejection
/// method for generating Poisson random variables", Insurance: Mathematics and Economics 12,
/// 1993) from 10 on: O(1) whatever the mean, ≈ 1.1 uniform pairs per variate, exact.
[[nodiscard]] inline std::uint64_t poisson(SplitMix64& rng, double mean) noexcept {
  if (!(mean > 0.0)) return 0;
  if (mean < 10.0) {
    const double floor = std::exp(-mean);
    std::uint64_t k = 0;
    for (double p = rng.uniform(); p > floor; p *= rng.uniform()) ++k;
    return k;
  }
  const double root = std::sqrt(mean);
  const double log_mean = std::log(mean);
  const double b = 0.931 + 2.53 * root;
  const double a = -0.059 + 0.02483 * b;
  const double inv_alpha = 1.1239 + 1.1328 / (b - 3.4);
  const double v_r = 0.9277 - 3.6224 / (b - 2.0);
  for (;;) {
    const double u = rng.uniform() - 0.5;
    const double v = rng.uniform();
    const double us = 0.5 - std::abs(u);
    const double kf = std::floor((2.0 * a / us + b) * u + mean + 0.43);
    if (us >= 0.07 && v <= v_r) return static_cast<std::uint64_t>(kf);  // the squeeze: kf ≥ 0 there
    if (kf < 0.0 || (us < 0.013 && v > us)) continue;
    const auto k = static_cast<std::uint64_t>(kf);
    if (std::log(v * inv_alpha / (a / (us * us) + b)) <= -mean + kf * log_mean - log_factorial(k)) return k;
  }
}

}  // namespace evlink::sim::emulator
