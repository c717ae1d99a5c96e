// The transmitter's bit schedule and its modulation m(t) ∈ [0, 1] (1 = LED fully on).
//
// Schedule (T = 1/bit_rate, L = frame bits per message from the framing, 1 = LED on):
//   [0, lead_in)              idle at idle_level
//   s_r = lead_in + r (L T + gap),  r = 0 .. repeats−1
//   [s_r + k T, s_r + (k+1) T)  frame bit k of repeat r
//   [s_r + L T, s_{r+1})      idle at idle_level (gap), and after the last repeat until the end.
// repeats = 0 repeats the message until end_us (the last one may be cut off by the end).
//
// Modulation. The commanded level changes at transition instants τ_n (a bit edge where the
// level changes). The LED follows with linear ramps: from its current level it moves toward
// the new target at slope 1/rise_time (upwards) or 1/fall_time (downwards) until it reaches it or
// the next transition starts; rise/fall = 0 is a step (right-continuous). m(t) is piecewise
// linear with breakpoints at every τ_n and at every ramp end.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "evlink/estimator/framing.hpp"

namespace evlink::sim {

/// Where the line is at an instant.
struct BitPosition {
  bool in_frame = false;     ///< inside a message's frame bits
  int repeat = -1;           ///< repeat index (−1 before the first message)
  int bit_index = -1;        ///< frame bit within the message (−1 when idle)
  int char_index = -1;       ///< character within the message (−1 when idle)
  int level = 1;             ///< commanded line level (0/1)
};

class Transmitter {
 public:
  struct Config {
    double bit_rate_hz = 5000.0;
    double rise_time_us = 1.0;
    double fall_time_us = 1.0;
    estimator::FrameFormat framing = estimator::FrameFormat::kUart7E2MsbFirst;
    std::string message = "evlink";
    int repeats = 1;            ///< 0 = repeat until end_us
    int idle_level = 1;
    double lead_in_us = 4000.0;
    double idle_gap_us = 4000.0;
    double end_us = 1e6;        ///< end of the simulation (µs)
  };

  /// Validates (ConfigError naming the field and its unit) and builds the schedule.
  explicit Transmitter(const Config& config);

  [[nodiscard]] const Config& config() const noexcept { return config_; }
  [[nodiscard]] double bit_period_us() const noexcept { return period_us_; }
  /// Frame bits of one message (1 = LED on).
  [[nodiscard]] const std::vector<std::uint8_t>& frame_bits() const noexcept { return bits_; }
  [[nodiscard]] int bits_per_char() const noexcept { return bits_per_char_; }
  [[nodiscard]] int repeat_count() const noexcept { return static_cast<int>(starts_.size()); }
  /// Start instant s_r of each message (µs).
  [[nodiscard]] std::span<const double> message_starts() const noexcept { return starts_; }

  /// m(t) ∈ [0, 1].
  [[nodiscard]] double modulation(double t_us) const noexcept;
  /// Commanded level and position in the message at t.
  [[nodiscard]] BitPosition position(double t_us) const noexcept;
  /// Every bit boundary of every message, s_r + k T for k = 0..L (µs, increasing).
  [[nodiscard]] std::span<const double> bit_edges() const noexcept { return edges_; }
  /// Instants where m(t) is not smooth: level transitions and ramp ends (µs, increasing).
  [[nodiscard]] std::span<const double> breakpoints() const noexcept { return breaks_; }

 private:
  Config config_;
  double period_us_ = 0.0;
  int bits_per_char_ = 0;
  std::vector<std::uint8_t> bits_;
  std::vector<double> starts_;
  std::vector<double> edges_;
  std::vector<double> trans_t_;       // transition instants τ_n
  std::vector<double> trans_m0_;      // m at τ_n
  std::vector<std::uint8_t> trans_target_;
  std::vector<double> breaks_;
};

}  // namespace evlink::sim
