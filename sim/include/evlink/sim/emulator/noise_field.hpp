// Background noise of the whole array as independent per-pixel Poisson processes.
//
// Rates of pixel k (Hz), frozen at construction from the seed:
//   leak   r_L,k = R_L · 10^(c_L · n_k)                        ON only
//          v2e subtract_leak_current: R_leak · 10^(noise_rate_cov_decades · N(0,1)) per pixel.
//   shot   r_S,k(I) = [R_bright + (R_dark − R_bright) · I_knee / (I + I_knee)] · 10^(c_S · n'_k)
//          ON with probability shot_on_fraction. Falls with irradiance, as v2e
//          generate_shot_noise (rate ×0.25 from dark to white) and as IEBCS's rates measured on a
//          real sensor (5–8 Hz per pixel at 0.1 lux, ≈0.1 Hz at 161 lux; data/noise_*.npy).
//   hot    r_H,k = R_hot for a seeded fraction of pixels, else 0; random polarity.
// The superposition over the array is a Poisson process of rate R = Σ_k r_k(B_k): the sparse
// emulator draws its count per window and uniform instants, the kind of each event with
// probability R_kind / R, and the pixel it hits by Walker/Vose alias sampling of that kind's
// per-pixel rates (O(1) per noise event, whatever the array size; hot pixels, which share one
// rate, by a uniform pick among them). On pixels lit by a transmitter (I > B) shot noise is
// thinned by r_S(I)/r_S(B) ≤ 1. Every noise event then goes through the pixel (refractory, reset).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/sim/emulator/config.hpp"
#include "evlink/sim/emulator/pixel_model.hpp"
#include "evlink/sim/emulator/random.hpp"

namespace evlink::sim::emulator {

/// Array-mean shot-noise rate at irradiance `lux` (Hz), before the per-pixel spread.
[[nodiscard]] double shot_rate_hz(const PixelConfig& config, double lux) noexcept;

/// Per-pixel noise rates and the alias table of the whole array.
class NoiseField {
 public:
  /// One draw: the pixel hit and what kind of noise it is.
  struct Draw {
    std::uint32_t index = 0;
    EventKind kind = EventKind::kLeak;
    bool on = true;
    double fraction = 0.0;  ///< alias-method fraction within the column (internal)
  };

  /// background: static irradiance of every pixel (lux), row-major, width × height.
  NoiseField(const PixelConfig& config, Geometry geometry, std::span<const float> background);

  [[nodiscard]] double leak_rate_hz(std::uint32_t index) const noexcept;
  [[nodiscard]] double shot_rate_hz(std::uint32_t index, double lux) const noexcept;
  [[nodiscard]] double hot_rate_hz(std::uint32_t index) const noexcept;
  [[nodiscard]] bool is_hot(std::uint32_t index) const noexcept { return hot_rate_hz(index) > 0.0; }
  /// One Bernoulli noise trial of pixel `index` over a frame interval [t0_us, t1_us] under
  /// irradiance `lux`, as the frame-based emulators (dense reference, video, key frames) draw
  /// noise (v2e): a hit with probability min(1, r(lux)·Δt), at a uniform instant inside the
  /// interval, of a kind chosen in proportion to the three rates (ON for leak, ON with
  /// shot_on_fraction for shot, either for hot). Random numbers: (seed, stream, index, 4·draw + 0..3),
  /// the last one keying the event's latency.
  struct FrameTrial {
    bool hit = false;
    double t_us = 0.0;
    EventKind kind = EventKind::kLeak;
    bool on = true;
    std::uint64_t latency_bits = 0;
  };
  [[nodiscard]] FrameTrial frame_trial(std::uint32_t index, double lux, double t0_us, double t1_us,
                                       std::uint64_t stream, std::uint64_t draw) const noexcept;
  /// Tabulates every pixel's leak and hot rate and shot-rate spread factor (24 B per pixel), the
  /// same values frame_trial() otherwise hashes (a normal draw and a power of ten) per call: for
  /// an emulator that draws a trial for every pixel many times per window.
  void tabulate_rates();

  /// Total rate of pixel k at its background (Hz).
  [[nodiscard]] double rate_hz(std::uint32_t index) const noexcept;
  /// Σ_k r_k(B_k) over the array (events/s).
  [[nodiscard]] double total_rate_hz() const noexcept { return total_hz_; }

  /// Draws the pixel and kind of the next noise event of the superposed process.
  [[nodiscard]] Draw sample(SplitMix64& rng) const noexcept {
    Draw d = draw(rng);
    resolve(d);
    return d;
  }
  /// The same in two halves, so that a caller drawing many events can overlap the memory
  /// accesses of the alias look-ups: draw() takes the random numbers (d.index holds the table
  /// column), prefetch() starts loading the table cell, resolve() finishes d.index.
  [[nodiscard]] Draw draw(SplitMix64& rng) const noexcept;
  void prefetch(const Draw& d) const noexcept;
  void resolve(Draw& d) const noexcept;

 private:
  struct AliasCell {
    float prob;
    std::uint32_t alias;
  };
  /// Alias table over `rates` (consumed); returns their sum.
  static double build_alias(std::vector<double>& rates, PixelArray<AliasCell>& table);

  PixelConfig config_;
  Geometry geometry_;
  std::span<const float> background_;
  double total_hz_ = 0.0;
  double kind_hz_[3] = {0.0, 0.0, 0.0};  // leak, shot, hot
  PixelArray<AliasCell> tables_[2];  // leak, shot
  std::vector<std::uint32_t> hot_pixels_;
  std::vector<double> leak_hz_, shot_scale_, hot_hz_;  // tabulate_rates(); empty otherwise
};

// Inline: the sparse emulator draws millions of these per simulated second.
inline NoiseField::Draw NoiseField::draw(SplitMix64& rng) const noexcept {
  Draw d;
  const double pick_kind = rng.uniform() * total_hz_;
  const double u = rng.uniform();
  const double pol = rng.uniform();
  int kind = pick_kind < kind_hz_[0] ? 0 : (pick_kind < kind_hz_[0] + kind_hz_[1] ? 1 : 2);
  while (kind_hz_[kind] <= 0.0) kind = (kind + 2) % 3;  // rounding at a boundary
  const std::size_t n = kind == 2 ? hot_pixels_.size() : tables_[kind].size();
  const double x = u * static_cast<double>(n);
  const std::size_t column = std::min(static_cast<std::size_t>(x), n - 1);
  d.index = static_cast<std::uint32_t>(column);
  d.fraction = x - static_cast<double>(column);
  if (kind == 0) {
    d.kind = EventKind::kLeak;
    d.on = true;
  } else if (kind == 1) {
    d.kind = EventKind::kShot;
    d.on = pol < config_.shot_on_fraction;
  } else {
    d.kind = EventKind::kHot;
    d.on = pol < 0.5;
    d.index = hot_pixels_[column];
  }
  return d;
}

inline void NoiseField::prefetch(const Draw& d) const noexcept {
#if defined(__GNUC__) || defined(__clang__)
  if (d.kind != EventKind::kHot) __builtin_prefetch(&tables_[static_cast<int>(d.kind) - 1][d.index]);
#else
  (void)d;
#endif
}

inline void NoiseField::resolve(Draw& d) const noexcept {
  if (d.kind == EventKind::kHot) return;  // draw() picked it
  const AliasCell& c = tables_[static_cast<int>(d.kind) - 1][d.index];
  if (!(d.fraction < static_cast<double>(c.prob))) d.index = c.alias;
}

/// Advances the pixel from s.t to t1 on a piece where its light goes linearly from i0 to i1 (lux),
/// with the noise event of `trial` when it falls inside [s.t, t1): the pixel is stepped to the
/// event's instant (light interpolated there), the event goes through it (lost while blind, then
/// counted in noise_blind), and the rest of the piece follows. What the frame-based emulators do
/// with each trial.
void step_with_trial(const PixelModel& model, PixelState& s, std::uint32_t index, double t1, double i0, double i1,
                     const NoiseField::FrameTrial& trial, RawEventBuffer& out, std::uint64_t& noise_blind);

}  // namespace evlink::sim::emulator
