// Reading any event stream in fixed time windows (e.g. the estimator's 4 ms packets) without
// loading the file: WindowReader pulls fixed-size chunks from an EventReader and hands out the
// events of [t0 + k·window, t0 + (k+1)·window) one window at a time, t0 being the first event's time.
#pragma once

#include <cstddef>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/io/event_stream.hpp"

namespace evlink::io {

class WindowReader {
 public:
  /// `reader` must outlive this object. window_us > 0 (µs); chunk_events ≥ 1 (events per read).
  WindowReader(EventReader& reader, TimeUs window_us, std::size_t chunk_events = std::size_t{1} << 16);

  /// Replaces `out` with the next window's events (an empty window inside a gap is returned as
  /// empty). Trigger events with t < window end are appended to *triggers. Returns false, with
  /// `out` empty, once the stream is exhausted. Events that go back in time (rare, and counted by
  /// the reader) stay in the window in which they were read. Memory: one chunk plus one window.
  bool next(std::vector<Event>& out, std::vector<TriggerEvent>* triggers = nullptr);

  [[nodiscard]] TimeUs window_start() const noexcept { return start_; }  ///< of the last window (µs)
  [[nodiscard]] TimeUs window_end() const noexcept { return start_ + window_; }  ///< exclusive (µs)

 private:
  bool refill();

  EventReader& reader_;
  TimeUs window_;
  std::vector<Event> chunk_;
  std::size_t pos_ = 0, len_ = 0;
  std::vector<TriggerEvent> pending_triggers_;
  TimeUs start_ = 0;
  bool started_ = false;
  bool exhausted_ = false;
};

}  // namespace evlink::io
