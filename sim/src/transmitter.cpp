// Bit schedule and modulation; equations in transmitter.hpp.
#include "evlink/sim/transmitter.hpp"

#include <algorithm>
#include <cmath>

#include "evlink/core/error.hpp"

namespace evlink::sim {

Transmitter::Transmitter(const Config& config) : config_(config) {
  require(std::isfinite(config.bit_rate_hz) && config.bit_rate_hz >= 1.0 && config.bit_rate_hz <= 1e6, "bit_rate_hz",
          "must be in [1, 1e6] Hz");
  period_us_ = 1e6 / config.bit_rate_hz;
  require(config.rise_time_us >= 0.0 && config.rise_time_us <= period_us_, "rise_time_us",
          "must be in [0, one bit period] µs");
  require(config.fall_time_us >= 0.0 && config.fall_time_us <= period_us_, "fall_time_us",
          "must be in [0, one bit period] µs");
  require(!config.message.empty(), "message", "must not be empty");
  require(config.repeats >= 0, "repeats", "must be >= 0 (0 = until the end)");
  require(config.idle_level == 0 || config.idle_level == 1, "idle_level", "must be 0 or 1");
  require(config.lead_in_us >= 0.0 && config.idle_gap_us >= 0.0, "lead_in_us", "idle times must be >= 0 µs");
  require(config.end_us > 0.0, "duration_us", "must be > 0 µs");

  bits_ = estimator::encode_text(config.message, config.framing);
  require(!bits_.empty(), "message", "encodes to no bits");
  bits_per_char_ = static_cast<int>(estimator::encode_text("A", config.framing).size());
  const double frame_us = static_cast<double>(bits_.size()) * period_us_;
  const double stride = frame_us + config.idle_gap_us;
  for (int r = 0;; ++r) {
    const double s = config.lead_in_us + r * stride;
    if (config.repeats > 0 ? r >= config.repeats : s >= config.end_us) break;
    starts_.push_back(s);
  }
  // Bit edges and level transitions.
  int level = config.idle_level;
  for (const double s : starts_) {
    for (std::size_t k = 0; k <= bits_.size(); ++k) {
      const double t = s + static_cast<double>(k) * period_us_;
      edges_.push_back(t);
      const int next = k < bits_.size() ? bits_[k] : config.idle_level;
      if (next != level) {
        trans_t_.push_back(t);
        trans_target_.push_back(static_cast<std::uint8_t>(next));
        level = next;
      }
    }
  }
  // Level at each transition (ramps may be cut short by the next one).
  double m = config.idle_level;
  trans_m0_.resize(trans_t_.size());
  for (std::size_t n = 0; n < trans_t_.size(); ++n) {
    if (n > 0) {
      const double dt = trans_t_[n] - trans_t_[n - 1];
      const bool up = trans_target_[n - 1] != 0;
      const double ramp = up ? config.rise_time_us : config.fall_time_us;
      const double target = up ? 1.0 : 0.0;
      const double reach = ramp <= 0.0 ? 1.0 : dt / ramp;
      m = up ? std::min(target, m + reach) : std::max(target, m - reach);
    }
    trans_m0_[n] = m;
    breaks_.push_back(trans_t_[n]);
    const bool up = trans_target_[n] != 0;
    const double ramp = up ? config.rise_time_us : config.fall_time_us;
    const double end = trans_t_[n] + ramp * (up ? 1.0 - m : m);
    const double next_t = n + 1 < trans_t_.size() ? trans_t_[n + 1] : end + 1.0;
    if (end > trans_t_[n] && end < next_t) breaks_.push_back(end);
  }
}

double Transmitter::modulation(double t_us) const noexcept {
  const auto it = std::upper_bound(trans_t_.begin(), trans_t_.end(), t_us);
  if (it == trans_t_.begin()) return config_.idle_level;
  const std::size_t n = static_cast<std::size_t>(it - trans_t_.begin()) - 1;
  const bool up = trans_target_[n] != 0;
  const double ramp = up ? config_.rise_time_us : config_.fall_time_us;
  const double dt = t_us - trans_t_[n];
  const double reach = ramp <= 0.0 ? 1.0 : dt / ramp;
  return up ? std::min(1.0, trans_m0_[n] + reach) : std::max(0.0, trans_m0_[n] - reach);
}

BitPosition Transmitter::position(double t_us) const noexcept {
  BitPosition p;
  p.level = config_.idle_level;
  const auto it = std::upper_bound(starts_.begin(), starts_.end(), t_us);
  if (it == starts_.begin()) return p;
  const std::size_t r = static_cast<std::size_t>(it - starts_.begin()) - 1;
  p.repeat = static_cast<int>(r);
  // + 1e-9: an instant computed as s + k T belongs to bit k despite rounding.
  const double k = std::floor((t_us - starts_[r]) / period_us_ + 1e-9);
  if (k >= 0.0 && k < static_cast<double>(bits_.size())) {
    p.in_frame = true;
    p.bit_index = static_cast<int>(k);
    p.char_index = p.bit_index / bits_per_char_;
    p.level = bits_[static_cast<std::size_t>(p.bit_index)];
  }
  return p;
}

}  // namespace evlink::sim
