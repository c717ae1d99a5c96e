// Window sorting and event-rate control (model in output_stage.hpp).
#include "evlink/sim/emulator/output_stage.hpp"

#include <algorithm>
#include <cmath>

#include "evlink/core/error.hpp"

namespace evlink::sim::emulator {

OutputStage::OutputStage(const SensorConfig& config, TimeUs window_us) : config_(config), window_us_(window_us) {
  require(window_us > 0, "window_us", "must be > 0 (µs)");
}

void OutputStage::flush(TimeUs t_begin, TimeUs t_end, const EventSink& sink, EmulatorStats& stats) {
  // Split into this window and later ones.
  now_.clear();
  later_.clear();
  for (const RawEvent& e : pending_) (e.t < t_end ? now_ : later_).push_back(e);
  pending_.swap(later_);

  // Counting sort on the µs offset: O(n + window), stable, so ties keep generation order.
  const auto span_us = static_cast<std::size_t>(t_end - t_begin);
  counts_.assign(span_us + 1, 0);
  for (const RawEvent& e : now_) ++counts_[static_cast<std::size_t>(e.t - t_begin) + 1];
  for (std::size_t i = 1; i <= span_us; ++i) counts_[i] += counts_[i - 1];
  events_.resize(now_.size());
  kinds_.resize(now_.size());
  for (const RawEvent& e : now_) {
    const std::uint32_t at = counts_[static_cast<std::size_t>(e.t - t_begin)]++;
    events_[at] = Event{e.x, e.y, static_cast<std::int16_t>(e.p), 0, e.t};
    kinds_[at] = e.kind;
  }

  // Event-rate control per counting period.
  if (config_.erc_max_rate_eps > 0.0 && !events_.empty()) {
    const TimeUs period = config_.erc_period_us;
    const auto budget = static_cast<std::size_t>(std::floor(config_.erc_max_rate_eps * static_cast<double>(period) * 1e-6));
    std::size_t write = 0;
    std::size_t i = 0;
    while (i < events_.size()) {
      const TimeUs slice = events_[i].t - (events_[i].t % period);
      std::size_t j = i;
      while (j < events_.size() && events_[j].t < slice + period) ++j;
      const std::size_t n = j - i;
      for (std::size_t q = 0; q < n; ++q) {
        const bool keep = n <= budget || ((q + 1) * budget / n > q * budget / n);
        if (keep) {
          events_[write] = events_[i + q];
          kinds_[write] = kinds_[i + q];
          ++write;
        } else {
          ++stats.erc_dropped;
        }
      }
      i = j;
    }
    events_.resize(write);
    kinds_.resize(write);
  }

  for (EventKind k : kinds_) ++stats.emitted[static_cast<int>(k)];
  ++stats.windows;
  stats.max_window_events = std::max<std::uint64_t>(stats.max_window_events, events_.size());
  if (sink) sink(OutputWindow{t_begin, t_end, EventSpan(events_), std::span<const EventKind>(kinds_)});
}

}  // namespace evlink::sim::emulator
