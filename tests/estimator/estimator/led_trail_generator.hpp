// Seeded synthetic stream of a blinking LED as an emulated EVK4 records it at indoor light
// (measured on `evlink simulate scenarios/paper/disk.yaml`): the pixels are too slow to follow the
// blinking one by one, so the LED shows as ON events at its own position while it is on (the
// pixels of the leading edge keep climbing) and OFF events along a trail behind it that decays
// for milliseconds; no pixel flips polarity at the bit rate. Plus uniform background noise.
// Used by the acquisition, decoder and pipeline tests of the estimator.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string_view>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/estimator/framing.hpp"

namespace evlink::estimator::testing_led {

struct LedTrailSpec {
  std::uint64_t seed = 1;
  double cx = 640, cy = 360, path_radius_px = 305;  ///< circular path (the paper's disk)
  double speed_px_s = 3000;                           ///< tangential speed (px/s)
  double phase_rad = 0;                               ///< start angle on the circle
  double bit_rate_hz = 5000;
  std::vector<std::uint8_t> bits;                     ///< line state per bit (1 = LED on)
  double on_rate_hz = 300'000;                        ///< ON events per second while lit
  double spot_sigma_px = 1.5;                         ///< spread of the ON events (px)
  double trail_rate_hz = 60'000;                      ///< OFF events per second along the trail
  double trail_mean_age_us = 3000;                    ///< mean age of a trail point (µs)
  double noise_rate_hz = 300'000;                     ///< uniform background events per second
  Geometry geometry = kEvk4Geometry;
};

/// Centre of the LED at time t (µs).
inline void led_position(const LedTrailSpec& s, double t_us, double& x, double& y) {
  const double a = s.phase_rad + s.speed_px_s / s.path_radius_px * t_us * 1e-6;
  x = s.cx + s.path_radius_px * std::cos(a);
  y = s.cy + s.path_radius_px * std::sin(a);
}

[[nodiscard]] inline TimeUs led_duration_us(const LedTrailSpec& s) {
  return static_cast<TimeUs>(static_cast<double>(s.bits.size()) * 1e6 / s.bit_rate_hz);
}

/// Time-sorted events of the spec.
[[nodiscard]] inline std::vector<Event> generate_led_trail(const LedTrailSpec& s) {
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double t_end = static_cast<double>(led_duration_us(s));
  const auto lit = [&](double t) {
    const auto k = static_cast<std::size_t>(t * 1e-6 * s.bit_rate_hz);
    return k < s.bits.size() && s.bits[k] != 0;
  };
  std::vector<Event> out;
  const auto push = [&](double t, double x, double y, int p) {
    const long xi = std::lround(x);
    const long yi = std::lround(y);
    if (xi < 0 || yi < 0 || xi >= s.geometry.width || yi >= s.geometry.height) return;
    Event e{};
    e.x = static_cast<std::uint16_t>(xi);
    e.y = static_cast<std::uint16_t>(yi);
    e.p = static_cast<std::int16_t>(p);
    e.t = static_cast<TimeUs>(t);
    out.push_back(e);
  };
  std::exponential_distribution<double> next_on(s.on_rate_hz * 1e-6);
  for (double t = next_on(rng); t < t_end; t += next_on(rng)) {
    if (!lit(t)) continue;
    double x = 0, y = 0;
    led_position(s, t, x, y);
    push(t, x + s.spot_sigma_px * gauss(rng), y + s.spot_sigma_px * gauss(rng), 1);
  }
  std::exponential_distribution<double> next_trail(s.trail_rate_hz * 1e-6);
  std::exponential_distribution<double> age(1.0 / s.trail_mean_age_us);
  for (double t = next_trail(rng); t < t_end; t += next_trail(rng)) {
    double x = 0, y = 0;
    led_position(s, t - age(rng), x, y);
    push(t, x + s.spot_sigma_px * gauss(rng), y + s.spot_sigma_px * gauss(rng), 0);
  }
  std::exponential_distribution<double> next_noise(s.noise_rate_hz * 1e-6);
  for (double t = next_noise(rng); t < t_end; t += next_noise(rng)) {
    push(t, u01(rng) * (s.geometry.width - 1), u01(rng) * (s.geometry.height - 1), u01(rng) < 0.5 ? 1 : 0);
  }
  std::stable_sort(out.begin(), out.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  return out;
}

/// Bits of `copies` copies of a message, each after lead_idle_bits of idle line, then 40 idle bits.
[[nodiscard]] inline std::vector<std::uint8_t> message_bits(std::string_view text, int copies, int lead_idle_bits) {
  std::vector<std::uint8_t> bits;
  for (int c = 0; c < copies; ++c) {
    const std::vector<std::uint8_t> one = encode_message(text, FrameFormat::kUart7E2MsbFirst, lead_idle_bits, 0);
    bits.insert(bits.end(), one.begin(), one.end());
  }
  bits.insert(bits.end(), 40, 1);
  return bits;
}

}  // namespace evlink::estimator::testing_led
