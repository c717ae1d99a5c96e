// Sim-to-real comparison of pooled beacon streams; see real_compare.hpp and docs/sim-to-real.md.
#include "evlink/sim/real_compare.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "evlink/core/error.hpp"
#include "evlink/estimator/framing.hpp"
#include "evlink/estimator/text_metrics.hpp"
#include "evlink/sim/emulator/emulator.hpp"
#include "evlink/sim/scene.hpp"
#include "evlink/sim/scene_source.hpp"

namespace evlink::sim {

void RealCompareConfig::validate() const {
  require(region_px >= 1 && region_px <= 63 && region_px % 2 == 1, "region_px", "must be odd and in [1, 63] (px)");
  require(bits <= 100'000'000, "bits", "must be ≤ 1e8 (bits)");
}

namespace {

// Nearest-rank percentile of a sorted vector.
double percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(std::llround(q * static_cast<double>(sorted.size() - 1)));
  return sorted[std::min(k, sorted.size() - 1)];
}

// First event at or after t (events time-sorted).
std::span<const estimator::PolarityEvent>::iterator first_from(std::span<const estimator::PolarityEvent> events,
                                                               TimeUs t) {
  return std::lower_bound(events.begin(), events.end(), t,
                          [](const estimator::PolarityEvent& e, TimeUs u) { return e.t < u; });
}

// The span's events: [t0, ceil(t0 + bits · T)).
std::span<const estimator::PolarityEvent> span_of(std::span<const estimator::PolarityEvent> events, TimeUs t0_us,
                                                  double period_us, std::size_t bits) {
  const auto t1_us = static_cast<TimeUs>(std::ceil(static_cast<double>(t0_us) + static_cast<double>(bits) * period_us));
  const auto first = first_from(events, t0_us);
  const auto last = std::lower_bound(first, events.end(), t1_us,
                                     [](const estimator::PolarityEvent& e, TimeUs u) { return e.t < u; });
  return {first, last};
}

// Events per quarter-bit bin on the bit grid from t0 (4 · bits bins; an event rounded onto the
// span's end goes to the last bin).
std::vector<std::uint32_t> quarter_bit_counts(std::span<const estimator::PolarityEvent> span, TimeUs t0_us,
                                              double period_us, std::size_t bits) {
  std::vector<std::uint32_t> counts(4 * bits, 0);
  const double quarter_us = period_us / 4.0;
  for (const estimator::PolarityEvent& e : span) {
    const auto k = static_cast<std::size_t>(static_cast<double>(e.t - t0_us) / quarter_us);
    ++counts[std::min(k, counts.size() - 1)];
  }
  return counts;
}

}  // namespace

PooledStreamStats measure_pooled(std::span<const estimator::PolarityEvent> events, TimeUs t0_us, double bit_rate_hz,
                                 std::size_t bits, const std::string& sent, estimator::OokDecoder::Config decoder) {
  require(std::isfinite(bit_rate_hz) && bit_rate_hz > 0.0, "bit_rate_hz", "must be > 0 (bit/s)");
  require(bits >= 1, "bits", "must be ≥ 1 (bits)");
  const double period_us = 1e6 / bit_rate_hz;
  const double span_us = static_cast<double>(bits) * period_us;
  const auto t1_us = static_cast<TimeUs>(std::ceil(static_cast<double>(t0_us) + span_us));
  const std::span<const estimator::PolarityEvent> span = span_of(events, t0_us, period_us, bits);

  PooledStreamStats s;
  s.span_s = span_us * 1e-6;
  s.events = span.size();
  s.event_rate_eps = static_cast<double>(s.events) / s.span_s;
  s.events_per_bit = static_cast<double>(s.events) / static_cast<double>(bits);
  std::uint64_t on = 0;
  for (const estimator::PolarityEvent& e : span) on += e.polarity > 0 ? 1U : 0U;
  const std::uint64_t off = s.events - on;
  s.on_off_ratio = off > 0 ? static_cast<double>(on) / static_cast<double>(off) : 0.0;

  // Quarter-bit bins aligned with the bit grid of the span (4 · bits bins).
  const std::vector<std::uint32_t> counts = quarter_bit_counts(span, t0_us, period_us, bits);
  std::vector<double> bins(counts.begin(), counts.end());
  double total = 0.0;
  std::size_t empty = 0;
  for (const double b : bins) {
    total += b;
    empty += b == 0.0 ? 1U : 0U;
  }
  s.quarter_bin_mean = total / static_cast<double>(bins.size());
  s.quarter_bin_empty_fraction = static_cast<double>(empty) / static_cast<double>(bins.size());
  std::sort(bins.begin(), bins.end());
  constexpr std::array<double, 6> kQ{0.10, 0.25, 0.50, 0.75, 0.90, 0.99};
  for (std::size_t i = 0; i < kQ.size(); ++i) s.quarter_bin_percentiles[i] = percentile(bins, kQ[i]);

  // Decoder: every event's level, for the peak levels; then the text score.
  decoder.trace_every = 1;
  estimator::OokDecoder dec(decoder);
  std::vector<double> levels;
  // The decoder hears the span only: its first edge (the first start bit) counts as the end of an
  // idle line, the same for both streams.
  levels.reserve(span.size());
  dec.set_trace_callback([&](const estimator::SignalSample& x) { levels.push_back(x.level); });
  dec.accept(span);
  dec.flush(t1_us);
  dec.finish();
  std::sort(levels.begin(), levels.end());
  s.level_p99 = percentile(levels, 0.99);
  s.level_p01 = percentile(levels, 0.01);
  const estimator::OokDecoder::Stats ds = dec.stats();
  s.theta_on = ds.theta_on;
  s.theta_off = ds.theta_off;
  s.decoded = dec.text();
  s.decoded_chars = s.decoded.size();
  const int per_char = estimator::FrameLayout::of(decoder.framing).bits_per_char();
  s.sent_chars = std::min(sent.size(), bits / static_cast<std::size_t>(per_char));
  const estimator::TextScore score = estimator::score_text(sent.substr(0, s.sent_chars), s.decoded, decoder.framing);
  s.character_accuracy = score.character_accuracy;
  s.bit_accuracy = 1.0 - score.bit_error_rate;
  return s;
}

PooledProfiles pooled_profiles(std::span<const estimator::PolarityEvent> events, TimeUs t0_us, double bit_rate_hz,
                               std::size_t bits, std::span<const std::uint8_t> line) {
  require(std::isfinite(bit_rate_hz) && bit_rate_hz > 0.0, "bit_rate_hz", "must be > 0 (bit/s)");
  require(bits >= 1, "bits", "must be ≥ 1 (bits)");
  const double period_us = 1e6 / bit_rate_hz;
  const double t0 = static_cast<double>(t0_us);
  PooledProfiles p;

  // Quarter-bit counts on the bit grid of the span (as measure_pooled), as rates and histograms.
  const double quarter_us = period_us / 4.0;
  const std::vector<std::uint32_t> counts =
      quarter_bit_counts(span_of(events, t0_us, period_us, bits), t0_us, period_us, bits);
  p.rate_eps.resize(counts.size());
  std::uint32_t most = 0;
  for (std::size_t k = 0; k < counts.size(); ++k) {
    p.rate_eps[k] = static_cast<double>(counts[k]) / (quarter_us * 1e-6);
    most = std::max(most, counts[k]);
  }
  p.bin_histogram.assign(static_cast<std::size_t>(most) + 1, 0.0);
  for (const std::uint32_t c : counts) p.bin_histogram[c] += 1.0 / static_cast<double>(counts.size());
  std::vector<std::uint32_t> per_bit(bits, 0);
  std::uint32_t most_per_bit = 0;
  for (std::size_t b = 0; b < bits; ++b) {
    per_bit[b] = counts[4 * b] + counts[4 * b + 1] + counts[4 * b + 2] + counts[4 * b + 3];
    most_per_bit = std::max(most_per_bit, per_bit[b]);
  }
  p.bit_histogram_width = std::max(1, static_cast<int>((most_per_bit + 49) / 50));
  p.bit_histogram.assign(most_per_bit / static_cast<std::uint32_t>(p.bit_histogram_width) + 1, 0.0);
  for (const std::uint32_t c : per_bit) {
    p.bit_histogram[c / static_cast<std::uint32_t>(p.bit_histogram_width)] += 1.0 / static_cast<double>(bits);
  }

  // Isolated edges: the two bits before equal, the four from the edge on equal to each other.
  const double eighth_us = period_us / PooledProfiles::kEdgeBinsPerBit;
  for (auto& v : p.edge_profile) v.assign(PooledProfiles::kEdgeBins, 0.0);
  const std::size_t n = std::min(line.size(), bits);
  for (std::size_t i = 2; i + 4 <= n; ++i) {
    const std::uint8_t b = line[i];
    if (b == line[i - 1] || line[i - 1] != line[i - 2] || line[i + 1] != b || line[i + 2] != b || line[i + 3] != b) continue;
    const int kind = b != 0 ? 0 : 1;  // 0: rise (ON events), 1: fall (OFF events)
    const double from = t0 + (static_cast<double>(i) - 1.0) * period_us;
    for (auto it = first_from(events, static_cast<TimeUs>(std::ceil(from))); it != events.end(); ++it) {
      const double x = (static_cast<double>(it->t) - from) / eighth_us;
      if (x >= PooledProfiles::kEdgeBins) break;
      if ((it->polarity > 0) == (kind == 0)) p.edge_profile[kind][static_cast<std::size_t>(x)] += 1.0;
    }
    ++p.edge_count[kind];
  }
  for (int kind = 0; kind < 2; ++kind) {
    if (p.edge_count[kind] == 0) continue;
    for (double& v : p.edge_profile[kind]) v /= static_cast<double>(p.edge_count[kind]);
  }
  return p;
}

double estimate_bit_rate(std::span<const estimator::PolarityEvent> events, TimeUs t0_us, double nominal_hz,
                         std::span<const std::uint8_t> line, double max_ppm) {
  require(std::isfinite(nominal_hz) && nominal_hz > 0.0, "bit_rate_hz", "must be > 0 (bit/s)");
  require(std::isfinite(max_ppm) && max_ppm >= 0.0 && max_ppm <= 1e5, "max_ppm", "must be in [0, 1e5] (ppm)");
  const double nominal_us = 1e6 / nominal_hz;
  const double t0 = static_cast<double>(t0_us);
  const auto score = [&](double ppm) {
    const double period = nominal_us * (1.0 + ppm * 1e-6);
    std::uint64_t hits = 0;
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == line[i - 1]) continue;
      const double edge = t0 + static_cast<double>(i) * period;
      const auto from = static_cast<TimeUs>(std::ceil(edge));
      const auto to = static_cast<TimeUs>(std::ceil(edge + 0.5 * period));
      auto it = first_from(events, from);
      if (it == events.end()) break;
      const bool rise = line[i] != 0;
      for (; it != events.end() && it->t < to; ++it) hits += ((it->polarity > 0) == rise) ? 1U : 0U;
    }
    return hits;
  };
  // Coarse grid, then a fine one around its best point (the score peaks over a width of about
  // 1/(4·bits) of the period, a few tens of ppm for a whole message).
  double best = 0.0;
  std::uint64_t best_hits = score(0.0);
  const auto scan = [&](double lo, double hi, double step) {
    for (double ppm = lo; ppm <= hi + 1e-9; ppm += step) {
      const std::uint64_t h = score(ppm);
      if (h > best_hits) {
        best_hits = h;
        best = ppm;
      }
    }
  };
  scan(-max_ppm, max_ppm, 25.0);
  scan(best - 25.0, best + 25.0, 1.0);
  return nominal_hz / (1.0 + best * 1e-6);
}

TimeUs find_message_start(std::span<const estimator::PolarityEvent> events, estimator::OokDecoder::Config decoder) {
  if (events.empty()) return 0;
  decoder.trace_capacity = 0;
  estimator::OokDecoder dec(decoder);
  dec.accept(events);
  dec.finish();
  const double period_us = dec.bit_rate_hz() > 0.0 ? 1e6 / dec.bit_rate_hz() : 0.0;
  // A message start the decoder saw after an idle line, not the stream's own start.
  const double not_before = static_cast<double>(events.front().t) + decoder.idle_bits_for_start * period_us;
  for (const estimator::DecodedChar& c : dec.chars()) {
    if (c.first_in_message && static_cast<double>(c.t_start) > not_before) return c.t_start;
  }
  return events.front().t;
}

PixelBox beacon_box(const Scenario& scenario, int region_px) {
  require(!scenario.transmitters.empty(), "transmitters", "the scenario has no transmitter");
  const Scene scene(scenario);
  const Eigen::Vector2d c = scene.transmitter(0).position_px(0.0);
  // Pixel centres are at integers: the pixel holding the centre is the rounded position.
  const int cx = static_cast<int>(std::lround(c.x()));
  const int cy = static_cast<int>(std::lround(c.y()));
  const int h = region_px / 2;
  const int w = scenario.camera.intrinsics.width_px;
  const int ht = scenario.camera.intrinsics.height_px;
  PixelBox b{std::max(0, cx - h), std::max(0, cy - h), std::min(w - 1, cx + h), std::min(ht - 1, cy + h)};
  require(b.x0 <= b.x1 && b.y0 <= b.y1, "transmitters[0].motion", "the beacon is outside the image (px)");
  return b;
}

std::vector<estimator::PolarityEvent> simulate_pooled(const Scenario& scenario, TimeUs end_us, int region_px) {
  const PixelBox box = beacon_box(scenario, region_px);
  const Scene scene(scenario);
  const SceneSource source(scene);
  const std::unique_ptr<emulator::EventEmulator> emulator_owner = emulator::make_emulator(scenario.emulator_config, source);
  emulator::EventEmulator& emu = *emulator_owner;
  const TimeUs window = emu.config().window_us;
  const TimeUs end = (std::max<TimeUs>(end_us, 1) + window - 1) / window * window;
  std::vector<estimator::PolarityEvent> out;
  emu.generate(end, [&](const emulator::OutputWindow& w) {
    for (const Event& e : w.events) {
      if (box.contains(e.x, e.y)) out.push_back({e.t, static_cast<std::int8_t>(e.p != 0 ? 1 : -1)});
    }
  });
  return out;
}

double first_message_start_us(const Scenario& scenario) {
  const Scene scene(scenario);
  const std::span<const double> starts = scene.transmitter(0).schedule().message_starts();
  require(!starts.empty(), "transmitters[0]", "no message fits in the duration (µs)");
  return starts.front();
}

RealComparison compare_real(const Scenario& scenario, std::span<const estimator::PolarityEvent> real_events,
                            const RealCompareConfig& config) {
  config.validate();
  require(!scenario.transmitters.empty(), "transmitters", "the scenario has no transmitter");
  require(!real_events.empty(), "real", "the recording holds no event");
  const TransmitterConfig& tx = scenario.transmitters.front();
  RealComparison c;
  c.bit_rate_hz = tx.bit_rate_hz;
  const int per_char = estimator::FrameLayout::of(tx.framing).bits_per_char();
  const std::size_t message_bits = tx.message.size() * static_cast<std::size_t>(per_char);
  c.bits = config.bits == 0 ? message_bits : std::min(config.bits, message_bits);
  require(c.bits >= 1, "bits", "the message is empty (bits)");
  c.box = beacon_box(scenario, config.region_px);

  estimator::OokDecoder::Config dec = scenario.estimator_config.decoder;
  dec.framing = tx.framing;
  if (config.true_bit_rate) dec.bit_rate_hz = tx.bit_rate_hz;

  const double start_us = first_message_start_us(scenario);
  const double span_us = static_cast<double>(c.bits) * 1e6 / tx.bit_rate_hz;
  const auto sim_t0 = static_cast<TimeUs>(std::llround(start_us));
  const auto sim_end = static_cast<TimeUs>(std::ceil(start_us + span_us)) + 1;
  require(sim_end <= scenario.duration_us + static_cast<TimeUs>(1e6 / tx.bit_rate_hz) + 1, "duration_us",
          "is shorter than the lead-in plus the analysed bits (µs)");
  const std::vector<estimator::PolarityEvent> sim_events = simulate_pooled(scenario, sim_end, config.region_px);
  c.sim = measure_pooled(sim_events, sim_t0, tx.bit_rate_hz, c.bits, tx.message, dec);
  c.sim_t0_us = sim_t0;
  c.real_t0_us = find_message_start(real_events, dec);
  const std::vector<std::uint8_t> line = estimator::encode_text(tx.message, tx.framing);
  const std::span<const std::uint8_t> sent_line(line.data(), std::min(line.size(), c.bits));
  c.real_bit_rate_hz = estimate_bit_rate(real_events, c.real_t0_us, tx.bit_rate_hz, sent_line);
  // The decoder is given the nominal rate, as a user would: it resynchronises on every start bit.
  c.real = measure_pooled(real_events, c.real_t0_us, c.real_bit_rate_hz, c.bits, tx.message, dec);
  c.sim_profiles = pooled_profiles(sim_events, c.sim_t0_us, tx.bit_rate_hz, c.bits, line);
  c.real_profiles = pooled_profiles(real_events, c.real_t0_us, c.real_bit_rate_hz, c.bits, line);
  return c;
}

bool within_factor(double real, double sim, double factor) noexcept {
  if (real == 0.0 && sim == 0.0) return true;
  if (real <= 0.0 || sim <= 0.0) return false;
  const double r = sim / real;
  return r >= 1.0 / factor && r <= factor;
}

std::vector<ComparedStatistic> compared_statistics(const RealComparison& c) {
  const PooledStreamStats& r = c.real;
  const PooledStreamStats& s = c.sim;
  std::vector<ComparedStatistic> v{
      {"event rate", "events/s", r.event_rate_eps, s.event_rate_eps, true},
      {"events per bit", "events", r.events_per_bit, s.events_per_bit, true},
      {"ON:OFF ratio", "", r.on_off_ratio, s.on_off_ratio, true},
      {"quarter-bit bin p10", "events", r.quarter_bin_percentiles[0], s.quarter_bin_percentiles[0], false},
      {"quarter-bit bin p25", "events", r.quarter_bin_percentiles[1], s.quarter_bin_percentiles[1], false},
      {"quarter-bit bin p50", "events", r.quarter_bin_percentiles[2], s.quarter_bin_percentiles[2], true},
      {"quarter-bit bin p75", "events", r.quarter_bin_percentiles[3], s.quarter_bin_percentiles[3], true},
      {"quarter-bit bin p90", "events", r.quarter_bin_percentiles[4], s.quarter_bin_percentiles[4], true},
      {"quarter-bit bin p99", "events", r.quarter_bin_percentiles[5], s.quarter_bin_percentiles[5], true},
      {"quarter-bit bin mean", "events", r.quarter_bin_mean, s.quarter_bin_mean, true},
      {"empty quarter-bit bins", "fraction", r.quarter_bin_empty_fraction, s.quarter_bin_empty_fraction, false},
      {"decoder level p99", "L", r.level_p99, s.level_p99, true},
      {"decoder level -p01", "L", -r.level_p01, -s.level_p01, true},
      {"decoder theta_on", "L", r.theta_on, s.theta_on, true},
      {"decoder -theta_off", "L", -r.theta_off, -s.theta_off, true},
      {"character accuracy", "fraction", r.character_accuracy, s.character_accuracy, true},
      {"bit accuracy", "fraction", r.bit_accuracy, s.bit_accuracy, true},
  };
  return v;
}

}  // namespace evlink::sim
