// Configuration of the event emulator: the pixel model, the sensor back-end and the numerics.
// One struct, with defaults, validated by the constructors of SparseEmulator and DenseEmulator
// (ConfigError naming the field and its unit). Presets: evk4() (documented defaults for a
// Prophesee EVK4 / Sony IMX636 with default biases), clean() (ideal pixel, no noise) and noisy().
// The model these numbers feed is written out in pixel_model.hpp and docs/emulator.md; the source
// of every preset value is given next to it in sim/src/emulator_config.cpp and in the docs.
#pragma once

#include <cstdint>
#include <string_view>

#include "evlink/core/event.hpp"

namespace evlink::sim::emulator {

/// Photoreceptor, change detector, readout timing and noise of one pixel (array-wide means and
/// spreads; per-pixel values are drawn from `seed`).
struct PixelConfig {
  // --- photoreceptor: u = ln(I + I_dark); dV/dt = 2π f_c(I) · (u − V)
  double dark_lux = 1.0;            ///< I_dark: dark-current floor of the lin-log response (lux)
  bool lowpass = true;              ///< false: V = u (infinite bandwidth)
  double cutoff_ref_hz = 4000.0;    ///< f_c at I + I_dark = cutoff_ref_lux (Hz)
  double cutoff_ref_lux = 1000.0;   ///< reference irradiance of cutoff_ref_hz (lux)
  double cutoff_min_hz = 1.0;       ///< lower clamp of f_c (Hz)
  double cutoff_max_hz = 12000.0;   ///< upper clamp of f_c (Hz)
  // --- change detector
  double threshold_on = 0.20;       ///< mean ON contrast threshold θ_on (log units)
  double threshold_off = 0.22;      ///< mean OFF contrast threshold θ_off (log units)
  double threshold_sigma = 0.02;    ///< per-pixel mismatch σ_θ, frozen (log units)
  double threshold_min = 0.01;      ///< lower clamp of a pixel's threshold (log units)
  double refractory_us = 10.0;      ///< blind time after the acknowledge (µs)
  // --- readout
  double latency_us = 10.0;         ///< mean crossing → timestamp latency (µs)
  double jitter_us = 3.0;           ///< σ of the latency, Gaussian, truncated at 0 (µs)
  // --- noise (independent per-pixel Poisson processes)
  double leak_rate_hz = 0.1;        ///< median ON leak rate per pixel (Hz)
  double leak_spread_decades = 0.1; ///< σ of log10 of the per-pixel leak rate (decades)
  double shot_rate_dark_hz = 6.0;   ///< shot-noise rate per pixel in the dark (Hz)
  double shot_rate_bright_hz = 0.02;///< shot-noise rate per pixel at high irradiance (Hz)
  double shot_knee_lux = 1.0;       ///< irradiance where the shot rate is halfway (lux)
  double shot_spread_decades = 0.1; ///< σ of log10 of the per-pixel shot-noise rate (decades)
  double shot_on_fraction = 0.5;    ///< probability that a shot-noise event is ON
  double hot_pixel_fraction = 2e-5; ///< fraction of hot pixels
  double hot_pixel_rate_hz = 20.0;  ///< event rate of a hot pixel (Hz), random polarity
  std::uint64_t seed = 1;           ///< seeds every random draw of the emulator

  [[nodiscard]] bool operator==(const PixelConfig&) const = default;
};

/// Sensor back-end after the pixels.
struct SensorConfig {
  double erc_max_rate_eps = 0.0;    ///< ERC: at most this many events/s pass (0 = off) (events/s)
  TimeUs erc_period_us = 200;       ///< ERC counting period; divides window_us (µs)

  [[nodiscard]] bool operator==(const SensorConfig&) const = default;
};

/// Everything the emulators need.
struct EmulatorConfig {
  PixelConfig pixel{};
  SensorConfig sensor{};
  TimeUs window_us = 1000;          ///< output window: the sink gets one sorted batch per window (µs)
  double max_motion_px = 0.5;       ///< largest transmitter motion between two samples (px)
  double max_log_step = 0.25;       ///< largest change of ln I per integration piece (log units)
  int max_pieces = 64;              ///< cap on integration pieces per pixel and step
  /// Speed option (sparse emulator): a modulation ramp of duration r with 2π·cutoff_max_hz·r ≤ this
  /// is taken as a step at its middle instead of being integrated piece by piece; 0 = exact.
  /// 0.2 (r ≤ 2.6 µs with evk4) changes event counts by ≈ 2 % (dimensionless)
  double max_ramp_relaxation = 0.0;
  /// KeyframeEmulator (moving background): largest image motion of the background between two
  /// key frames (px); the spacing is the largest window_us / n that keeps to it.
  double keyframe_max_motion_px = 0.5;
  /// ... but never below this spacing (µs): a faster background then moves further per key.
  double keyframe_min_us = 10.0;

  /// EVK4 / IMX636 with default biases (values and sources in emulator_config.cpp and docs).
  [[nodiscard]] static EmulatorConfig evk4();
  /// Ideal pixel: infinite bandwidth, equal thresholds without mismatch, no refractory period,
  /// no latency, no noise (as v2e's "clean", without its 0.02 mismatch).
  [[nodiscard]] static EmulatorConfig clean();
  /// Strongly noisy sensor (v2e's "noisy" preset plus hot pixels and jitter).
  [[nodiscard]] static EmulatorConfig noisy();
  /// Preset by name: "evk4", "clean" or "noisy" (ConfigError otherwise).
  [[nodiscard]] static EmulatorConfig preset(std::string_view name);
};

/// Throws ConfigError naming the first invalid field and its unit.
void validate(const EmulatorConfig& config);

}  // namespace evlink::sim::emulator
