// Sensor back-end: collects the events the pixels emit (already latency-shifted and quantised to
// 1 µs), sorts each output window by timestamp, applies the optional event-rate limit and hands
// the window to the sink.
//
// Event-rate control: the IMX636's ERC drops events to keep the output under a set rate
// (docs.prophesee.ai hw/manuals/esp.html; openeb imx636 erc module). Modelled as: in each counting
// period of erc_period_us (aligned to t = 0), if n events arrive and the budget is
// N = ⌊rate · period⌋, N of them are kept, evenly spread over the n in time order (event i is kept
// when ⌊(i+1)·N/n⌋ > ⌊i·N/n⌋), the others are dropped and counted. The real ERC works with a
// drop-rate feedback over the previous period; evenly thinning the current one is the same in the
// steady state and keeps the stage causal within a window.
//
// Memory: the buffer holds one window of events plus those whose stamp latency pushed into a
// later window (bounded by latency + 8 jitter σ).
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/sim/emulator/config.hpp"
#include "evlink/sim/emulator/pixel_model.hpp"

namespace evlink::sim::emulator {

/// One output window: the events with t_begin ≤ t < t_end, sorted by t, and their labels.
struct OutputWindow {
  TimeUs t_begin = 0;
  TimeUs t_end = 0;
  EventSpan events;
  std::span<const EventKind> kinds;  ///< same length as events
};

/// Receives each window in time order. The spans are valid only during the call.
using EventSink = std::function<void(const OutputWindow&)>;

/// Counters kept by the emulators (all since construction).
struct EmulatorStats {
  std::uint64_t emitted[4] = {0, 0, 0, 0};  ///< events delivered, by EventKind
  std::uint64_t erc_dropped = 0;            ///< events dropped by the rate limit
  std::uint64_t noise_blind = 0;            ///< noise events that hit a blind pixel (lost)
  std::uint64_t shot_thinned = 0;           ///< shot-noise draws thinned on lit pixels
  std::uint64_t windows = 0;                ///< windows delivered
  std::uint64_t steps = 0;                  ///< pixel integration steps (work measure)
  std::uint64_t max_window_events = 0;      ///< largest window delivered (events)

  [[nodiscard]] std::uint64_t total_emitted() const noexcept {
    return emitted[0] + emitted[1] + emitted[2] + emitted[3];
  }
};

class OutputStage {
 public:
  OutputStage(const SensorConfig& config, TimeUs window_us);

  /// Where the pixels append their events (any order).
  [[nodiscard]] RawEventBuffer& buffer() noexcept { return pending_; }

  /// Delivers every buffered event with t < t_end (all have t ≥ t_begin) as one sorted window;
  /// keeps the later ones for the next call.
  void flush(TimeUs t_begin, TimeUs t_end, const EventSink& sink, EmulatorStats& stats);

 private:
  SensorConfig config_;
  TimeUs window_us_;
  RawEventBuffer pending_;
  RawEventBuffer later_;
  RawEventBuffer now_;
  std::vector<std::uint32_t> counts_;
  std::vector<Event> events_;
  std::vector<EventKind> kinds_;
};

}  // namespace evlink::sim::emulator
