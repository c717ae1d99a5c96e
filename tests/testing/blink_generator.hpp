// Seeded synthetic scenes for the spatial filter and acquisition tests and benchmarks: a blinking
// (optionally moving) LED blob, uniform background noise, a moving bright bar (a non-blinking edge)
// and a hot pixel. Every event carries a label of its source, so tests can measure what a stage kept
// of each. Header-only; no data files.
//
// The event model is deliberately simple (no contrast threshold, no log-intensity): at each LED
// transition every pixel of the disc fires with probability p_fire, 1..max_events_per_edge events of
// the transition's polarity, each after a latency in [0, max_latency_us].
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

#include "evlink/core/event.hpp"

namespace evlink::testing {

/// Where a synthetic event came from.
enum class Source : std::uint8_t { kNoise, kBlob, kBar, kHotPixel };

/// Events with their sources, parallel arrays.
struct LabelledStream {
  std::vector<Event> events;
  std::vector<Source> sources;

  void add(const Event& e, Source s) {
    events.push_back(e);
    sources.push_back(s);
  }
  /// Stable sort by time (the order stages expect), keeping labels aligned.
  void sort_by_time() {
    std::vector<std::size_t> order(events.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return events[a].t < events[b].t; });
    std::vector<Event> e(events.size());
    std::vector<Source> s(sources.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
      e[i] = events[order[i]];
      s[i] = sources[order[i]];
    }
    events = std::move(e);
    sources = std::move(s);
  }
  [[nodiscard]] std::size_t count(Source s) const {
    return static_cast<std::size_t>(std::count(sources.begin(), sources.end(), s));
  }
  /// Index range [first, last) of the events with t in [t0, t1) (requires sort_by_time()).
  [[nodiscard]] std::pair<std::size_t, std::size_t> range(TimeUs t0, TimeUs t1) const {
    const auto lo =
        std::lower_bound(events.begin(), events.end(), t0, [](const Event& e, TimeUs t) { return e.t < t; });
    const auto hi =
        std::lower_bound(events.begin(), events.end(), t1, [](const Event& e, TimeUs t) { return e.t < t; });
    return {static_cast<std::size_t>(lo - events.begin()), static_cast<std::size_t>(hi - events.begin())};
  }
};

/// A disc-shaped LED that toggles at blink_hz (two transitions per period), moving at constant velocity.
struct BlinkingBlob {
  double x0_px = 640.0;  ///< centre at t0 (px)
  double y0_px = 360.0;
  double vx_px_per_s = 0.0;  ///< velocity (px/s)
  double vy_px_per_s = 0.0;
  double radius_px = 4.0;       ///< pixels with distance ≤ radius fire (px)
  double blink_hz = 2000.0;     ///< full ON/OFF periods per second (Hz)
  double phase = 0.0;           ///< first transition at t0 + phase · half period, phase in [0, 1)
  double p_fire = 0.9;          ///< probability that a pixel responds to a transition
  int max_events_per_edge = 2;  ///< 1..n events per responding pixel
  TimeUs max_latency_us = 30;   ///< latency spread (µs); capped at a quarter period

  [[nodiscard]] double x_at(TimeUs t, TimeUs t0) const {
    return x0_px + vx_px_per_s * 1e-6 * static_cast<double>(t - t0);
  }
  [[nodiscard]] double y_at(TimeUs t, TimeUs t0) const {
    return y0_px + vy_px_per_s * 1e-6 * static_cast<double>(t - t0);
  }
};

/// Appends the blob's events in [t0, t1). Events are not sorted (call sort_by_time()).
inline void add_blinking_blob(LabelledStream& out, const BlinkingBlob& b, Geometry g, TimeUs t0, TimeUs t1,
                              std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double half_period_us = 0.5e6 / b.blink_hz;
  const auto latency_cap =
      static_cast<TimeUs>(std::max(0.0, std::min<double>(static_cast<double>(b.max_latency_us), half_period_us / 2.0)));
  std::uniform_int_distribution<TimeUs> latency(0, latency_cap);
  std::uniform_int_distribution<int> burst(1, std::max(1, b.max_events_per_edge));
  bool rising = true;
  for (double tk = static_cast<double>(t0) + b.phase * half_period_us; tk < static_cast<double>(t1);
       tk += half_period_us, rising = !rising) {
    const auto t_edge = static_cast<TimeUs>(std::llround(tk));
    const double cx = b.x_at(t_edge, t0);
    const double cy = b.y_at(t_edge, t0);
    const int xlo = std::max(0, static_cast<int>(std::floor(cx - b.radius_px)));
    const int xhi = std::min(g.width - 1, static_cast<int>(std::ceil(cx + b.radius_px)));
    const int ylo = std::max(0, static_cast<int>(std::floor(cy - b.radius_px)));
    const int yhi = std::min(g.height - 1, static_cast<int>(std::ceil(cy + b.radius_px)));
    for (int y = ylo; y <= yhi; ++y) {
      for (int x = xlo; x <= xhi; ++x) {
        const double dx = x - cx;
        const double dy = y - cy;
        if (dx * dx + dy * dy > b.radius_px * b.radius_px || u01(rng) >= b.p_fire) continue;
        const int n = burst(rng);
        for (int i = 0; i < n; ++i) {
          const TimeUs t = t_edge + latency(rng);
          if (t >= t1) continue;
          out.add(make_event(t, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), rising ? 1 : 0),
                  Source::kBlob);
        }
      }
    }
  }
}

/// Appends uniform background noise: a Poisson process of rate_hz over the whole array, random polarity.
inline void add_uniform_noise(LabelledStream& out, Geometry g, double rate_hz, TimeUs t0, TimeUs t1,
                              std::uint64_t seed) {
  if (rate_hz <= 0.0) return;
  std::mt19937_64 rng(seed);
  std::exponential_distribution<double> gap_us(rate_hz * 1e-6);
  std::uniform_int_distribution<int> ux(0, g.width - 1);
  std::uniform_int_distribution<int> uy(0, g.height - 1);
  std::bernoulli_distribution on(0.5);
  for (double t = static_cast<double>(t0) + gap_us(rng); t < static_cast<double>(t1); t += gap_us(rng)) {
    out.add(make_event(static_cast<TimeUs>(t), static_cast<std::uint16_t>(ux(rng)), static_cast<std::uint16_t>(uy(rng)),
                       on(rng) ? 1 : 0),
            Source::kNoise);
  }
}

/// A bright vertical bar, width_px wide and rows [y0_px, y1_px], moving horizontally: each pixel
/// gets an ON run when the bar arrives and an OFF run when it leaves (a non-blinking moving edge).
struct MovingBar {
  double x0_px = 100.0;         ///< bar centre at t0 (px)
  double vx_px_per_s = 1000.0;  ///< horizontal speed (px/s, ≠ 0)
  double width_px = 10.0;
  int y0_px = 100;
  int y1_px = 200;  ///< inclusive
  double p_fire = 0.9;
  int max_events_per_edge = 3;
  double p_wrong_polarity = 0.02;  ///< sensor noise: an edge event with the other polarity
  TimeUs max_latency_us = 200;
};

/// Appends the bar's events in [t0, t1).
inline void add_moving_bar(LabelledStream& out, const MovingBar& bar, Geometry g, TimeUs t0, TimeUs t1,
                           std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::uniform_int_distribution<TimeUs> latency(0, bar.max_latency_us);
  std::uniform_int_distribution<int> burst(1, std::max(1, bar.max_events_per_edge));
  const double dir = bar.vx_px_per_s > 0.0 ? 1.0 : -1.0;
  for (int x = 0; x < g.width; ++x) {
    // The column is covered while |x - centre(t)| ≤ width/2.
    const double t_in = static_cast<double>(t0) + 1e6 * (x - dir * bar.width_px / 2.0 - bar.x0_px) / bar.vx_px_per_s;
    const double t_out = static_cast<double>(t0) + 1e6 * (x + dir * bar.width_px / 2.0 - bar.x0_px) / bar.vx_px_per_s;
    for (const auto& [t_edge, polarity] : {std::pair{t_in, 1}, std::pair{t_out, 0}}) {
      if (t_edge < static_cast<double>(t0) || t_edge >= static_cast<double>(t1)) continue;
      for (int y = std::max(0, bar.y0_px); y <= std::min<int>(g.height - 1, bar.y1_px); ++y) {
        if (u01(rng) >= bar.p_fire) continue;
        const int n = burst(rng);
        for (int i = 0; i < n; ++i) {
          const TimeUs t = static_cast<TimeUs>(t_edge) + latency(rng);
          if (t >= t1) continue;
          const int p = u01(rng) < bar.p_wrong_polarity ? 1 - polarity : polarity;
          out.add(make_event(t, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), p), Source::kBar);
        }
      }
    }
  }
}

/// Appends a hot pixel firing at rate_hz (regular, jittered), alternating polarity with
/// probability p_alternate (hot pixels of real sensors often oscillate).
inline void add_hot_pixel(LabelledStream& out, std::uint16_t x, std::uint16_t y, double rate_hz, double p_alternate,
                          TimeUs t0, TimeUs t1, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double period_us = 1e6 / rate_hz;
  int p = 1;
  for (double t = static_cast<double>(t0) + u01(rng) * period_us; t < static_cast<double>(t1);
       t += period_us * (0.8 + 0.4 * u01(rng))) {
    out.add(make_event(static_cast<TimeUs>(t), x, y, p), Source::kHotPixel);
    if (u01(rng) < p_alternate) p = 1 - p;
  }
}

/// Splits the events with t in [t0, t1) into packets of packet_us: returns the index of each
/// packet's first event, then the index one past the last event before t1 (requires sorted events).
inline std::vector<std::size_t> packet_bounds(const std::vector<Event>& events, TimeUs t0, TimeUs t1,
                                              TimeUs packet_us) {
  std::vector<std::size_t> bounds;
  auto it = events.begin();
  const auto before = [](const Event& e, TimeUs tt) { return e.t < tt; };
  for (TimeUs t = t0; t < t1; t += packet_us) {
    it = std::lower_bound(it, events.end(), t, before);
    bounds.push_back(static_cast<std::size_t>(it - events.begin()));
  }
  bounds.push_back(static_cast<std::size_t>(std::lower_bound(it, events.end(), t1, before) - events.begin()));
  return bounds;
}

}  // namespace evlink::testing
