#include "evlink/io/window_reader.hpp"

#include <algorithm>

#include "evlink/core/error.hpp"

namespace evlink::io {

WindowReader::WindowReader(EventReader& reader, TimeUs window_us, std::size_t chunk_events)
    : reader_(reader), window_(window_us) {
  require(window_us > 0, "window_us", "must be > 0 (µs)");
  require(chunk_events >= 1, "chunk_events", "must be ≥ 1 (events)");
  chunk_.resize(chunk_events);
}

bool WindowReader::refill() {
  if (exhausted_) return false;
  pos_ = 0;
  len_ = reader_.read(chunk_, &pending_triggers_);
  if (len_ == 0) exhausted_ = true;
  return len_ > 0;
}

bool WindowReader::next(std::vector<Event>& out, std::vector<TriggerEvent>* triggers) {
  out.clear();
  if (pos_ == len_ && !refill()) {
    // Release triggers after the last event with the last window.
    if (triggers) triggers->insert(triggers->end(), pending_triggers_.begin(), pending_triggers_.end());
    pending_triggers_.clear();
    return false;
  }
  if (!started_) {
    started_ = true;
    start_ = chunk_[pos_].t;
  } else {
    start_ += window_;
  }
  const TimeUs end = start_ + window_;
  for (;;) {
    std::size_t j = pos_;
    while (j < len_ && chunk_[j].t < end) ++j;
    out.insert(out.end(), chunk_.begin() + static_cast<std::ptrdiff_t>(pos_), chunk_.begin() + static_cast<std::ptrdiff_t>(j));
    pos_ = j;
    if (pos_ < len_ || !refill()) break;
  }
  if (triggers) {
    const auto split = std::stable_partition(pending_triggers_.begin(), pending_triggers_.end(),
                                             [end](const TriggerEvent& tr) { return tr.t < end; });
    triggers->insert(triggers->end(), pending_triggers_.begin(), split);
    pending_triggers_.erase(pending_triggers_.begin(), split);
  }
  return true;
}

}  // namespace evlink::io
