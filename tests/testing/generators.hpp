// Seeded synthetic event streams for tests (no data files needed).
#pragma once

#include <cstdint>
#include <vector>

#include "evlink/core/event.hpp"

namespace evlink::testing {

/// Recipe for a random but realistic CD stream: time-sorted, with bursts of equal timestamps,
/// horizontal runs of same-polarity pixels (which EVT3/EVT2.1 writers vectorise), border pixels,
/// and occasional long gaps (so streams cross the 24-bit EVT3 and 34-bit EVT2 wraps).
struct StreamSpec {
  std::uint64_t seed = 1;
  std::size_t count = 10'000;
  Geometry geometry = kEvk4Geometry;
  TimeUs t0 = 0;
  double p_same_time = 0.4;     ///< probability the next event shares the previous timestamp
  double p_run = 0.2;           ///< probability of starting a horizontal run of 2..40 pixels
  double p_border = 0.05;       ///< probability an event sits on the array border
  double p_gap = 0.0005;        ///< probability of a long gap (1..max_gap_us)
  TimeUs max_step_us = 50;      ///< ordinary time steps are uniform in [1, max_step_us]
  TimeUs max_gap_us = 20'000'000;
};

[[nodiscard]] std::vector<Event> random_stream(const StreamSpec& spec);

/// Random trigger edges in [t_begin, t_end], sorted, alternating polarity, channel 0..1.
[[nodiscard]] std::vector<TriggerEvent> random_triggers(std::uint64_t seed, std::size_t count,
                                                        TimeUs t_begin, TimeUs t_end);

}  // namespace evlink::testing
