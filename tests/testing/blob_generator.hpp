// Seeded synthetic events of one blinking LED blob moving in the image, with ground truth, for the
// tracker tests and benchmarks (header-only so that it needs no change to evlink_testing).
//
// Model: the LED is an elliptical Gaussian blob with standard deviations (sigma_major,
// sigma_minor) along its axes, orientation theta0 + spin·t, whose centre follows a straight line
// or a circle at constant speed. It transmits NRZ bits at bit_rate_hz (idle high before t0); each
// level change emits a burst of Poisson(events_per_edge) events — ON at a rising edge, OFF at a
// falling one — with exponentially distributed latencies (mean edge_latency_us) after the edge,
// each at a position drawn from N(centre(t_event), Σ(t_event)) and rounded to the pixel grid.
// Background noise is a Poisson process of noise_rate_hz events, uniform in a square of half-width
// noise_halfwidth_px around the true centre (what a spatial filter lets through), random polarity.
// Events outside the sensor are dropped. The stream is sorted by time.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <span>
#include <vector>

#include "evlink/core/event.hpp"

namespace evlink::testing {

enum class BlobPath {
  kLine,    ///< x0 + speed·t·(cos heading, sin heading)
  kCircle,  ///< centre (cx, cy), radius, angular position phase0 + speed·t / radius
};

struct BlobSpec {
  std::uint64_t seed = 1;
  TimeUs t0 = 0;                   ///< start of the stream (µs)
  TimeUs duration_us = 200'000;    ///< length of the stream (µs)
  BlobPath path = BlobPath::kLine;
  double speed_px_per_s = 1000.0;  ///< along the path (px/s)
  double x0 = 200.0, y0 = 200.0;   ///< line: position at t0 (px)
  double heading_rad = 0.5;        ///< line: direction of motion (rad)
  double cx = 640.0, cy = 360.0;   ///< circle: centre (px)
  double radius_px = 305.0;        ///< circle: radius (px)
  double phase0_rad = 0.0;         ///< circle: angular position at t0 (rad)
  double sigma_major_px = 3.0;     ///< blob standard deviation along its major axis (px)
  double sigma_minor_px = 2.5;     ///< along its minor axis (px)
  double theta0_rad = 0.3;         ///< orientation of the major axis at t0 (rad)
  double spin_rad_per_s = 0.0;     ///< rotation rate of the blob's axes (rad/s)
  double bit_rate_hz = 2000.0;     ///< NRZ bit rate (bits/s)
  std::vector<int> bits;           ///< repeated bit pattern; empty: 0101… (an edge every bit)
  double events_per_edge = 100.0;  ///< mean events per LED edge
  double edge_latency_us = 60.0;   ///< mean event latency after an edge (µs)
  double noise_rate_hz = 2000.0;   ///< background events per second near the blob
  double noise_halfwidth_px = 30.0;  ///< half-width of the noise square around the centre (px)
  Geometry geometry = kEvk4Geometry;
};

/// Ground truth at one instant.
struct BlobTruth {
  TimeUs t = 0;
  double x = 0, y = 0;                    ///< centre (px)
  double vx = 0, vy = 0;                  ///< velocity (px/s)
  double semi_major = 0, semi_minor = 0;  ///< standard deviations along the axes (px)
  double theta = 0;                       ///< orientation of the major axis (rad, unwrapped)
  bool led_on = true;
};

/// Value of bit k (k >= 0) of the spec's pattern.
[[nodiscard]] inline int blob_bit(const BlobSpec& spec, std::int64_t k) {
  if (spec.bits.empty()) return static_cast<int>(k % 2);
  return spec.bits[static_cast<std::size_t>(k % static_cast<std::int64_t>(spec.bits.size()))] != 0 ? 1 : 0;
}

/// Ground truth of spec at time t (µs).
[[nodiscard]] inline BlobTruth blob_truth(const BlobSpec& spec, TimeUs t) {
  BlobTruth out;
  out.t = t;
  const double s = static_cast<double>(t - spec.t0) * 1e-6;
  if (spec.path == BlobPath::kLine) {
    const double c = std::cos(spec.heading_rad);
    const double sn = std::sin(spec.heading_rad);
    out.x = spec.x0 + spec.speed_px_per_s * s * c;
    out.y = spec.y0 + spec.speed_px_per_s * s * sn;
    out.vx = spec.speed_px_per_s * c;
    out.vy = spec.speed_px_per_s * sn;
  } else {
    const double w = spec.speed_px_per_s / spec.radius_px;
    const double a = spec.phase0_rad + w * s;
    out.x = spec.cx + spec.radius_px * std::cos(a);
    out.y = spec.cy + spec.radius_px * std::sin(a);
    out.vx = -spec.radius_px * w * std::sin(a);
    out.vy = spec.radius_px * w * std::cos(a);
  }
  out.semi_major = spec.sigma_major_px;
  out.semi_minor = spec.sigma_minor_px;
  out.theta = spec.theta0_rad + spec.spin_rad_per_s * s;
  if (t < spec.t0) {
    out.led_on = true;
  } else {
    const auto k = static_cast<std::int64_t>(std::floor(s * spec.bit_rate_hz));
    out.led_on = blob_bit(spec, k) != 0;
  }
  return out;
}

/// Generated events with counts of their origins.
struct BlobStream {
  std::vector<Event> events;
  std::size_t signal_events = 0;
  std::size_t noise_events = 0;
};

/// Generates the stream described by spec (deterministic for a given spec.seed).
[[nodiscard]] inline BlobStream generate_blob_events(const BlobSpec& spec) {
  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::poisson_distribution<int> per_edge(spec.events_per_edge);
  std::exponential_distribution<double> latency(1.0 / std::max(spec.edge_latency_us, 1e-9));
  BlobStream out;
  const TimeUs t_end = spec.t0 + spec.duration_us;
  const double bit_us = 1e6 / spec.bit_rate_hz;
  out.events.reserve(static_cast<std::size_t>(
      static_cast<double>(spec.duration_us) * 1e-6 *
          (spec.bit_rate_hz * spec.events_per_edge * 1.2 + spec.noise_rate_hz * 1.2) +
      64.0));

  const auto emit = [&](double x, double y, TimeUs t, int p) {
    const long xi = std::lround(x);
    const long yi = std::lround(y);
    if (xi < 0 || yi < 0 || !spec.geometry.contains(static_cast<std::uint32_t>(xi), static_cast<std::uint32_t>(yi))) {
      return false;
    }
    out.events.push_back(make_event(t, static_cast<std::uint16_t>(xi), static_cast<std::uint16_t>(yi), p));
    return true;
  };

  int level = 1;  // idle high before t0
  for (std::int64_t k = 0;; ++k) {
    const auto t_edge = spec.t0 + static_cast<TimeUs>(std::llround(static_cast<double>(k) * bit_us));
    if (t_edge >= t_end) break;
    const int bit = blob_bit(spec, k);
    if (bit == level) continue;
    level = bit;
    const int n = per_edge(rng);
    for (int i = 0; i < n; ++i) {
      const TimeUs t = t_edge + static_cast<TimeUs>(std::floor(latency(rng)));
      if (t >= t_end) continue;
      const BlobTruth g = blob_truth(spec, t);
      const double c = std::cos(g.theta);
      const double sn = std::sin(g.theta);
      const double a = normal(rng) * g.semi_major;
      const double b = normal(rng) * g.semi_minor;
      if (emit(g.x + c * a - sn * b, g.y + sn * a + c * b, t, bit)) ++out.signal_events;
    }
  }

  if (spec.noise_rate_hz > 0.0) {
    std::exponential_distribution<double> gap(spec.noise_rate_hz * 1e-6);
    double t = static_cast<double>(spec.t0);
    for (;;) {
      t += gap(rng);
      if (t >= static_cast<double>(t_end)) break;
      const auto ti = static_cast<TimeUs>(t);
      const BlobTruth g = blob_truth(spec, ti);
      const double x = g.x + (2.0 * unit(rng) - 1.0) * spec.noise_halfwidth_px;
      const double y = g.y + (2.0 * unit(rng) - 1.0) * spec.noise_halfwidth_px;
      if (emit(x, y, ti, unit(rng) < 0.5 ? 1 : 0)) ++out.noise_events;
    }
  }
  std::stable_sort(out.events.begin(), out.events.end(),
                   [](const Event& l, const Event& r) { return l.t < r.t; });
  return out;
}

/// One packet of a stream: its events and its end time (µs).
struct BlobPacket {
  EventSpan events;
  TimeUs t_end = 0;
};

/// Splits time-sorted events into consecutive packets [t_begin + k·packet_us, t_begin + (k+1)·packet_us)
/// up to t_end; each packet's t_end is the end of its interval minus 1 µs (the last time it can hold).
[[nodiscard]] inline std::vector<BlobPacket> split_packets(std::span<const Event> events, TimeUs t_begin,
                                                           TimeUs t_end, TimeUs packet_us) {
  std::vector<BlobPacket> out;
  std::size_t i = 0;
  while (i < events.size() && events[i].t < t_begin) ++i;
  for (TimeUs a = t_begin; a < t_end; a += packet_us) {
    const TimeUs b = std::min(a + packet_us, t_end);
    const std::size_t first = i;
    while (i < events.size() && events[i].t < b) ++i;
    out.push_back(BlobPacket{EventSpan(events.data() + first, i - first), b - 1});
  }
  return out;
}

/// Position error of a tracker run packet by packet over a stream.
struct TrackScore {
  double rmse_px = 0;          ///< RMS centre error after the warm-up packets (px)
  double max_error_px = 0;     ///< largest centre error after the warm-up packets (px)
  double axis_rmse_px = 0;     ///< RMS error of semi_major and semi_minor against the blob's σ (px)
  std::size_t scored = 0;      ///< packets scored
  bool lost = false;           ///< lost() at any packet after the warm-up
  bool all_finite = true;      ///< every estimate finite with semi_major >= semi_minor > 0
};

/// Adds ON events while the LED is dark, at rate_hz, uniform in a disc of radius_px centred
/// behind_px behind the blob along its motion: the background a gate widened by coasting catches
/// in a long dark run (emulated EVK4: noise and the stragglers of the pixels the LED just left).
inline void add_dark_run_background(const BlobSpec& spec, BlobStream& stream, double rate_hz, double behind_px,
                                    double radius_px, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::exponential_distribution<double> gap(rate_hz * 1e-6);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double t_end = static_cast<double>(spec.t0 + spec.duration_us);
  for (double t = static_cast<double>(spec.t0) + gap(rng); t < t_end; t += gap(rng)) {
    const BlobTruth g = blob_truth(spec, static_cast<TimeUs>(t));
    if (g.led_on) continue;
    const double speed = std::max(std::hypot(g.vx, g.vy), 1e-9);
    const double r = radius_px * std::sqrt(unit(rng));
    const double a = 2.0 * std::numbers::pi * unit(rng);
    const double x = g.x - behind_px * g.vx / speed + r * std::cos(a);
    const double y = g.y - behind_px * g.vy / speed + r * std::sin(a);
    if (x < 0.0 || y < 0.0 || x >= spec.geometry.width || y >= spec.geometry.height) continue;
    stream.events.push_back(Event{static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), 1, 0, static_cast<TimeUs>(t)});
    ++stream.noise_events;
  }
  std::stable_sort(stream.events.begin(), stream.events.end(), [](const Event& l, const Event& r2) { return l.t < r2.t; });
}

/// Feeds the packets of events to tracker (already reset) and scores each estimate() against
/// blob_truth at the packet end. Duck-typed: TrackerT needs accept(EventSpan, TimeUs), estimate()
/// returning x, y, semi_major, semi_minor, and lost().
template <class TrackerT>
[[nodiscard]] TrackScore score_track(TrackerT& tracker, const BlobSpec& spec, std::span<const Event> events,
                                     TimeUs packet_us, std::size_t warmup_packets) {
  TrackScore out;
  double se = 0.0;
  double sa = 0.0;
  std::size_t k = 0;
  for (const BlobPacket& p : split_packets(events, spec.t0, spec.t0 + spec.duration_us, packet_us)) {
    tracker.accept(p.events, p.t_end);
    const auto e = tracker.estimate();
    const bool finite = std::isfinite(e.x) && std::isfinite(e.y) && std::isfinite(e.semi_major) &&
                        std::isfinite(e.semi_minor) && e.semi_minor > 0.0 && e.semi_major >= e.semi_minor;
    out.all_finite = out.all_finite && finite;
    if (k++ < warmup_packets) continue;
    const BlobTruth g = blob_truth(spec, p.t_end);
    const double err = std::hypot(e.x - g.x, e.y - g.y);
    se += err * err;
    sa += 0.5 * ((e.semi_major - g.semi_major) * (e.semi_major - g.semi_major) +
                 (e.semi_minor - g.semi_minor) * (e.semi_minor - g.semi_minor));
    out.max_error_px = std::max(out.max_error_px, err);
    out.lost = out.lost || tracker.lost();
    ++out.scored;
  }
  if (out.scored > 0) {
    out.rmse_px = std::sqrt(se / static_cast<double>(out.scored));
    out.axis_rmse_px = std::sqrt(sa / static_cast<double>(out.scored));
  }
  return out;
}

}  // namespace evlink::testing
