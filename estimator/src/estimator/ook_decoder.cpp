// Streaming OOK demodulator + UART framer (model and design notes in ook_decoder.hpp).
//
//   L_i = exp(-alpha (t_i - t_{i-1})) L_{i-1} + c sigma_i        Wang et al., IROS 2022, eq. (1)
//   state = +1 if L > theta_on, -1 if L < theta_off, else unchanged (Schmitt trigger)
//
// Times are integer µs in the interface and double µs inside (bit phases are fractional).
#include "evlink/estimator/ook_decoder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "evlink/core/error.hpp"

namespace evlink::estimator {

namespace {

constexpr int kMaxFrameEdges = 48;  // edges considered inside one character window
constexpr std::size_t kRise = 0;
constexpr std::size_t kFall = 1;
constexpr int kLongRun = 3;         // run class index of runs of 4 bits and more
constexpr TimeUs kNever = std::numeric_limits<TimeUs>::max();

std::size_t dir_index(int dir) noexcept { return dir > 0 ? kRise : kFall; }

TimeUs ceil_us(double t) noexcept {
  if (t >= 9.0e18) return kNever;
  return static_cast<TimeUs>(std::ceil(t));
}

}  // namespace

// One character decision: the edges of its window, the soft bits sampled from them and the
// event counts of every bit.
struct OokDecoder::Frame {
  int n = 0;                                   // edges in the window
  std::array<TimeUs, kMaxFrameEdges> t{};      // raw edge times
  std::array<double, kMaxFrameEdges> tc{};     // delay-corrected edge times
  std::array<std::int8_t, kMaxFrameEdges> dir{};
  int state_before = 1;                        // line state before the first edge of the window
  double phase = 0.0;                          // start of bit 0 (µs)
  std::array<double, kMaxFrameBits> soft{};    // 2 * (time high / T) - 1 per bit
  std::array<std::uint8_t, kMaxFrameBits> bits{};
  std::array<std::array<double, kFeatures>, kMaxFrameBits> feat{};  // ON/OFF counts per half bit
  bool parity_ok = true;                       // as received
  bool corrected = false;
};

OokDecoder::OokDecoder() : OokDecoder(Config{}) {}

OokDecoder::OokDecoder(const Config& config)
    : config_(validated(config)),
      layout_(FrameLayout::of(config_.framing)),
      frame_bits_(layout_.bits_per_char()),
      edges_(config_.edge_capacity),
      est_events_(config_.bit_rate_hz > 0.0 ? 1 : config_.estimation_buffer),
      trace_(std::max<std::size_t>(config_.trace_capacity, 1)) {
  reset();
}

const OokDecoder::Config& OokDecoder::validated(const Config& c) {
  require(std::isfinite(c.bit_rate_hz) && (c.bit_rate_hz == 0.0 || (c.bit_rate_hz >= 1.0 && c.bit_rate_hz <= 1e6)),
          "bit_rate_hz", "must be in [1, 1e6] bit/s, or 0 to estimate it from the data");
  require(c.framing == FrameFormat::kUart7E2MsbFirst || c.framing == FrameFormat::kUart8N1LsbFirst, "framing",
          "unknown frame format");
  const FrameLayout layout = FrameLayout::of(c.framing);
  require(std::isfinite(c.contrast) && c.contrast > 0.0, "contrast", "must be > 0 (units of L per event)");
  require(std::isfinite(c.corner_fraction) && c.corner_fraction > 0.0 && c.corner_fraction <= 10.0,
          "corner_fraction", "must be in (0, 10] (corner frequency / bit rate)");
  require(std::isfinite(c.kappa) && c.kappa > 0.0 && c.kappa < 1.0, "kappa",
          "must be in (0, 1) (threshold / mean run peak)");
  require(std::isfinite(c.peak_ema_beta) && c.peak_ema_beta > 0.0 && c.peak_ema_beta <= 1.0, "peak_ema_beta",
          "must be in (0, 1] (EMA weight per run)");
  require(std::isfinite(c.min_threshold) && c.min_threshold >= 0.0, "min_threshold", "must be >= 0 (units of L)");
  require(std::isfinite(c.initial_threshold) && c.initial_threshold > 0.0, "initial_threshold",
          "must be > 0 (units of L)");
  require(std::isfinite(c.theta_on) && c.theta_on > 0.0, "theta_on", "must be > 0 (units of L)");
  require(std::isfinite(c.theta_off) && c.theta_off < 0.0, "theta_off", "must be < 0 (units of L)");
  require(std::isfinite(c.idle_bits_for_start) && c.idle_bits_for_start > layout.longest_high_run(),
          "idle_bits_for_start",
          "must exceed the longest high run inside a character (" + std::to_string(layout.longest_high_run()) +
              " bits)");
  require(std::isfinite(c.idle_bits_for_end) && c.idle_bits_for_end >= c.idle_bits_for_start, "idle_bits_for_end",
          "must be >= idle_bits_for_start (bits)");
  require(std::isfinite(c.latency_beta) && c.latency_beta > 0.0 && c.latency_beta <= 1.0, "latency_beta",
          "must be in (0, 1] (EMA weight per edge)");
  require(std::isfinite(c.phase_gain) && c.phase_gain > 0.0 && c.phase_gain <= 1.0, "phase_gain",
          "must be in (0, 1] (weight of the measured start edge)");
  require(std::isfinite(c.period_gain) && c.period_gain >= 0.0 && c.period_gain <= 1.0, "period_gain",
          "must be in [0, 1] (EMA weight per character)");
  require(std::isfinite(c.anomaly_weight) && c.anomaly_weight >= 0.0, "anomaly_weight", "must be >= 0");
  require(std::isfinite(c.context_beta) && c.context_beta > 0.0 && c.context_beta <= 1.0, "context_beta",
          "must be in (0, 1] (EMA weight per bit)");
  require(std::isfinite(c.phase_search_bits) && c.phase_search_bits >= 0.0 && c.phase_search_bits < 0.5,
          "phase_search_bits", "must be in [0, 0.5) (bits)");
  require(std::isfinite(c.resync_bits) && c.resync_bits >= 0.0 && c.resync_bits <= 2.0, "resync_bits",
          "must be in [0, 2] (bits)");
  require(c.estimation_edges >= 16, "estimation_edges", "must be >= 16 (edges)");
  require(c.estimation_buffer >= 1024, "estimation_buffer", "must be >= 1024 (events)");
  require(std::isfinite(c.min_bit_rate_hz) && c.min_bit_rate_hz > 0.0, "min_bit_rate_hz", "must be > 0 (bit/s)");
  require(std::isfinite(c.max_bit_rate_hz) && c.max_bit_rate_hz > 2.0 * c.min_bit_rate_hz, "max_bit_rate_hz",
          "must be > 2 * min_bit_rate_hz (bit/s)");
  require(c.trace_every >= 1, "trace_every", "must be >= 1 (events)");
  require(c.edge_capacity >= 64, "edge_capacity", "must be >= 64 (edges)");
  return c;
}

void OokDecoder::reset() {
  level_ = 0.0;
  level_on_ = 0.0;
  t_last_ = 0;
  have_event_ = false;
  t_first_ = 0;
  state_ = 0;
  run_extreme_ = 0.0;
  peak_on_ = peak_off_ = 0.0;
  n_peak_on_ = n_peak_off_ = 0;
  theta_on_ = config_.adaptive_thresholds ? config_.initial_threshold : config_.theta_on;
  theta_off_ = config_.adaptive_thresholds ? -config_.initial_threshold : config_.theta_off;
  for (auto& b : bins_) b = {0, 0};
  bin_lo_.fill(std::numeric_limits<float>::infinity());
  hold_on_ = 0.0;
  n_hold_on_ = 0;
  bin_head_ = -1;
  edges_.clear();
  unverified_ = false;
  verified_ = 0;
  hunts_ = 0;
  bad_run_ = 0;
  // Centred mode serves the tracked pipeline, which joins a transmission wherever acquisition
  // found the LED: its first falling edge, not only a first edge that falls, may start a message.
  restart_ = config_.centred_thresholds;
  skip_run_ = config_.centred_thresholds;
  mode_ = Mode::kSearch;
  phase_us_ = 0.0;
  last_phase_us_ = -1.0;
  acquire_ = true;
  deadline_ = kNever;
  next_first_ = false;
  lead_run_ = kLongRun;
  history_ = 0xF;
  for (auto& row : delay_) row.fill(0.0);
  for (auto& row : delay_n_) row.fill(0);
  context_ = {};
  count_scale_ = 0.0;
  chars_.clear();
  stats_ = Stats{};
  trace_.clear();
  trace_count_ = 0;
  est_edges_.clear();
  est_level_ = 0.0;
  est_state_ = 0;
  rate_estimated_ = false;
  period_us_ = nominal_period_us_ = 0.0;
  alpha_per_us_ = 0.0;
  est_events_.clear();
  if (config_.bit_rate_hz > 0.0) {
    estimating_ = false;
    start_rate(1e6 / config_.bit_rate_hz, 0);
  } else {
    estimating_ = true;
    est_edges_.reserve(config_.estimation_edges + 1);
  }
}

void OokDecoder::start_rate(double period_us, TimeUs t0) {
  period_us_ = nominal_period_us_ = period_us;
  alpha_per_us_ = 2.0 * std::numbers::pi * config_.corner_fraction / period_us;
  for (std::size_t dt = 0; dt < kDecayTable; ++dt) decay_[dt] = std::exp(-alpha_per_us_ * static_cast<double>(dt));
  bin_width_us_ = period_us / static_cast<double>(kBinsPerBit);
  bins_per_us_ = 1.0 / bin_width_us_;
  bin_origin_us_ = static_cast<double>(t0);
  bin_head_ = -1;
}

// ------------------------------------------------------------------------------------------
// Input

void OokDecoder::on_event(TimeUs t, int polarity) {
  const int sigma = polarity > 0 ? 1 : -1;
  ++stats_.events;
  if (estimating_) {
    estimator_event(t, sigma);
    return;
  }
  process_event(t, sigma);
}

void OokDecoder::accept(std::span<const PolarityEvent> events) {
  for (const auto& e : events) on_event(e.t, e.polarity);
}

void OokDecoder::accept(EventSpan events) {
  for (const auto& e : events) on_event(e.t, signed_polarity(e));
}

void OokDecoder::process_event(TimeUs t, int sigma) {
  if (t >= deadline_) run_deadlines(t);
  const bool first = !have_event_;
  if (first) {
    have_event_ = true;
    t_first_ = t;
    level_ = 0.0;
    level_on_ = 0.0;
    if (bin_origin_us_ > static_cast<double>(t) || bin_head_ < 0) bin_origin_us_ = static_cast<double>(t);
  }
  double decayed = level_;  // L just before this event (the end of its decay since the last one)
  if (!first && t > t_last_) {
    const TimeUs dt = t - t_last_;
    const double before_decay = level_;
    const double before_decay_on = level_on_;
    const double decay = dt < static_cast<TimeUs>(kDecayTable) ? decay_[static_cast<std::size_t>(dt)]
                                                                : std::exp(-alpha_per_us_ * static_cast<double>(dt));
    level_ *= decay;
    level_on_ *= decay;
    decayed = level_;
    // L(t) is continuous between events: a threshold it crossed while decaying is an edge at the
    // crossing time, not at this event (which may well be the first event of the next run).
    if (config_.centred_thresholds) decay_crossing(t_last_, before_decay, level_, before_decay_on);
  } else if (!first) {
    t = t_last_;  // out-of-order timestamps count as simultaneous with the previous event
  }
  t_last_ = t;
  level_ += config_.contrast * sigma;
  if (sigma > 0) level_on_ += config_.contrast;
  if (config_.centred_thresholds && config_.adaptive_thresholds && state_ != 0 && !edges_.empty() &&
      static_cast<double>(t - edges_.back().t) > config_.idle_bits_for_end * period_us_) {
    // No edge for longer than any message allows: the learnt extrema no longer describe the
    // signal (e.g. the burst of a transmitter appearing in the region set A+ far above its
    // steady swing). Start learning them again.
    peak_on_ = peak_off_ = 0.0;
    n_peak_on_ = n_peak_off_ = 0;
    n_hold_on_ = 0;
    hold_on_ = 0.0;
    theta_on_ = config_.initial_threshold;
    theta_off_ = -config_.initial_threshold;
    run_extreme_ = level_;
    restart_ = true;
    skip_run_ = true;
    provisional_off_threshold();
  }

  // Event counts per bin (oldest bins are recycled as time advances).
  const auto bin = static_cast<std::int64_t>(std::floor((static_cast<double>(t) - bin_origin_us_) * bins_per_us_));
  if (bin > bin_head_) {
    const std::int64_t from = std::max(bin_head_ + 1, bin - static_cast<std::int64_t>(kBinCount) + 1);
    for (std::int64_t i = from; i <= bin; ++i) {
      bins_[static_cast<std::size_t>(i) % kBinCount] = {0, 0};
      bin_lo_[static_cast<std::size_t>(i) % kBinCount] = std::numeric_limits<float>::infinity();
    }
    bin_head_ = bin;
  }
  if (bin >= 0 && bin > bin_head_ - static_cast<std::int64_t>(kBinCount)) {
    const auto u = static_cast<std::size_t>(bin) % kBinCount;
    auto& cell = bins_[u][sigma > 0 ? 0 : 1];
    if (cell < std::numeric_limits<std::uint16_t>::max()) ++cell;
    bin_lo_[u] = std::min(bin_lo_[u], static_cast<float>(std::min(decayed, level_)));
  }

  // Schmitt trigger with per-run extremum tracking (for the adaptive thresholds).
  int flip = 0;
  if (state_ >= 0 && level_ < theta_off_) {
    flip = -1;
  } else if (state_ <= 0 && level_ > theta_on_ && rise_backed(level_on_)) {
    flip = 1;
  }
  if (flip != 0) {
    schmitt_flip(t, flip);
  } else if ((state_ > 0 && level_ > run_extreme_) || (state_ < 0 && level_ < run_extreme_)) {
    run_extreme_ = level_;
    provisional_off_threshold();
  }

  if (config_.trace_capacity > 0 || trace_cb_) {
    if (trace_count_++ % config_.trace_every == 0) {
      const SignalSample smp{t, static_cast<float>(level_), static_cast<float>(theta_on_),
                             static_cast<float>(theta_off_), static_cast<std::int8_t>(state_)};
      if (config_.trace_capacity > 0) trace_.push_back(smp);
      if (trace_cb_) trace_cb_(smp);
    }
  }
}

double OokDecoder::half_band(double level_on, double level_off) const noexcept {
  return std::max(0.5 * (level_on - level_off) * config_.kappa, config_.min_threshold);
}

void OokDecoder::provisional_off_threshold() noexcept {
  if (!config_.centred_thresholds || !config_.adaptive_thresholds || state_ == 0) return;
  // The run in progress swings further than the learnt mean extremum (or no extremum is known
  // yet, after the start or a re-learn): centre the opposite threshold on this run's extremum
  // now, not only at the next flip, or a signal whose swing grew past the thresholds (L from a
  // freshly joined stream, a brighter LED) never flips back. An unknown off level is taken as 0:
  // an LED that is off sends no events and L decays to 0.
  const double a_on = n_peak_on_ > 0 ? peak_on_ : 0.0;
  const double a_off = n_peak_off_ > 0 ? peak_off_ : 0.0;
  if (state_ > 0 && (n_peak_on_ == 0 || run_extreme_ > a_on)) {
    const double mid = 0.5 * (run_extreme_ + a_off);
    double raised = mid - half_band(run_extreme_, a_off);
    if (n_hold_on_ > 0) {
      // ... but not above the level long on runs hold (learn_hold) less the hysteresis
      // half-width. This run's extremum may be a transient, not a grown swing: after a long dark
      // run the pixels have fully relaxed and answer the next rising edge with an ON burst far
      // above the level the lit LED then holds (emulated EVK4, 1 kHz: L peaks at 16-28 and
      // settles at ~7.5). A threshold centred on the burst lies just below or above that level,
      // and L settling from the burst, or a dip of the level, read as the LED switching off.
      const double half = half_band(a_on, a_off);
      raised = std::min(raised, std::max(theta_off_, hold_on_ - half));
    }
    theta_off_ = raised;
  } else if (state_ < 0 && n_peak_off_ > 0 && run_extreme_ < a_off) {
    const double mid = 0.5 * (a_on + run_extreme_);
    theta_on_ = mid + half_band(a_on, run_extreme_);
  }
}

void OokDecoder::learn_hold(TimeUs t_rise, TimeUs t_fall) noexcept {
  // The level an on run holds: the lowest L (continuous L(t), per count bin) from one bit after
  // its rising edge (past the ON burst) to half a bit before its falling edge (before the fall
  // itself), from runs long enough for that stretch to last a bit period. The lowest, not the
  // mean: a threshold must stay below the dips of the level. Averaged over runs like A+/-.
  // Cost: one pass over the run's bins per falling edge, none per event.
  const double T = period_us_;
  const double from = static_cast<double>(t_rise) + T;
  const double to = static_cast<double>(t_fall) - 0.5 * T;
  if (to - from < T || bin_head_ < 0) return;
  const std::int64_t oldest = std::max<std::int64_t>(bin_head_ - static_cast<std::int64_t>(kBinCount) + 1, 0);
  const std::int64_t i0 = std::max(oldest, static_cast<std::int64_t>(std::ceil((from - bin_origin_us_) * bins_per_us_)));
  const std::int64_t i1 = std::min(bin_head_, static_cast<std::int64_t>(std::floor((to - bin_origin_us_) * bins_per_us_)) - 1);
  double low = std::numeric_limits<double>::infinity();
  for (std::int64_t i = i0; i <= i1; ++i) {
    low = std::min(low, static_cast<double>(bin_lo_[static_cast<std::size_t>(i) % kBinCount]));
  }
  if (!std::isfinite(low)) return;
  ++n_hold_on_;
  hold_on_ += std::max(config_.peak_ema_beta, 1.0 / static_cast<double>(n_hold_on_)) * (low - hold_on_);
}

bool OokDecoder::rise_backed(double level_on) const noexcept {
  // Only a brightening makes ON events, so a rising edge must be made of them: the ON events
  // alone (their own leaky integral L_on, same alpha and c) must amount to half the hysteresis
  // band. A bright LED close by answers a falling edge with an OFF tail lasting ~2 bits (the
  // pixels' OFF response relaxes slowly) and a rising edge with a short ON burst: A- lies far
  // below -A+ and the centred theta_on below 0. In a long dark run, once the tail has ended,
  // L returns towards 0 through that theta_on with no ON event at all, which read as the LED
  // switching on: a space (0100000) came out as '#' (0100011). A real rise after such a run,
  // or after a short one (L climbing from deep below 0), has L_on far above the bound.
  // Whenever theta_on >= half the band this is implied (L_on >= L > theta_on), so the test only
  // acts when theta_on is low or negative. Paper mode: theta_on > 0, implied likewise.
  return !config_.centred_thresholds || level_on >= 0.5 * (theta_on_ - theta_off_);
}

void OokDecoder::decay_crossing(TimeUs t_from, double from, double to, double from_on) {
  // Pure decay moves L monotonically towards 0, so only a threshold of the same sign as L can be
  // crossed: a falling edge when θ_off > 0, a rising one when θ_on < 0 (centred thresholds only),
  // the latter only if the ON events carry it (rise_backed; L_on decays by the same factor).
  int flip = 0;
  double threshold = 0.0;
  if (state_ > 0 && theta_off_ > 0.0 && from >= theta_off_ && to < theta_off_) {
    flip = -1;
    threshold = theta_off_;
  } else if (state_ < 0 && theta_on_ < 0.0 && from <= theta_on_ && to > theta_on_ &&
             rise_backed(from_on * (theta_on_ / from))) {
    flip = 1;
    threshold = theta_on_;
  }
  if (state_ < 0 && to < run_extreme_) run_extreme_ = to;  // the off run's minimum lies just before this event
  if (flip == 0) return;
  // from·exp(−α τ) = threshold  ⇒  τ = ln(from / threshold) / α.
  const double tau = std::log(from / threshold) / alpha_per_us_;
  const TimeUs tc = t_from + static_cast<TimeUs>(std::ceil(std::max(0.0, tau)));
  schmitt_flip(tc, flip);
  run_extreme_ = to;
}

void OokDecoder::schmitt_flip(TimeUs t, int flip) {
  // Centred mode: the first run after the stream start or a re-learn is not learnt from; it
  // usually holds the burst of a transmitter appearing in the region, far above its steady swing.
  const bool learn_run = !(config_.centred_thresholds && skip_run_);
  if (state_ != 0) skip_run_ = false;
  if (config_.adaptive_thresholds && state_ != 0 && learn_run) {
    const double b = config_.peak_ema_beta;
    if (state_ > 0) {
      ++n_peak_on_;
      const double w = std::max(b, 1.0 / static_cast<double>(n_peak_on_));
      peak_on_ += w * (run_extreme_ - peak_on_);
    } else {
      ++n_peak_off_;
      const double w = std::max(b, 1.0 / static_cast<double>(n_peak_off_));
      peak_off_ += w * (run_extreme_ - peak_off_);
    }
    if (config_.centred_thresholds && n_peak_on_ > 0 && n_peak_off_ > 0) {
      // Hysteresis around the middle of the two mean extrema: an LED whose pixels answer mostly
      // with ON events (emulated EVK4 at 5–10 kHz: OFF bursts are rare) swings L between ≈ 0 and
      // A+, where thresholds symmetric about 0 never see the falling edge.
      const double mid = 0.5 * (peak_on_ + peak_off_);
      const double half = half_band(peak_on_, peak_off_);
      theta_on_ = mid + half;
      theta_off_ = mid - half;
    } else if (state_ > 0) {
      theta_on_ = std::max(config_.kappa * peak_on_, config_.min_threshold);
    } else {
      theta_off_ = std::min(config_.kappa * peak_off_, -config_.min_threshold);
    }
  }
  if (learn_run && config_.centred_thresholds && config_.adaptive_thresholds && state_ > 0 && !edges_.empty()) {
    learn_hold(edges_.back().t, t);
  }
  if (config_.centred_thresholds && config_.adaptive_thresholds && flip < 0 && n_peak_off_ == 0) {
    // The first fall after the stream start or a re-learn: no off run has been seen, so θ_on is
    // still the initial threshold, far below the L of a lit LED (emulated EVK4, 1 kHz: L holds
    // ~20 on the idle line). L decays from there for a while and every event of that decay lay
    // above it: the fall was undone at once, the start bit of the first character lost. Centre
    // the band on the run just ended and an off level of 0, as provisional_off_threshold() does
    // for θ_off, so that only the next real rise ends the off run.
    const double a_on = std::max(run_extreme_, n_peak_on_ > 0 ? peak_on_ : 0.0);
    const double half = half_band(a_on, 0.0);
    theta_on_ = std::max(theta_on_, 0.5 * a_on + half);
  }
  const int before = state_;
  state_ = flip;
  run_extreme_ = level_;
  ++stats_.edges;
  const Edge e{t, static_cast<std::int8_t>(flip)};
  edges_.push_back(e);
  if (before != 0 || flip < 0) on_edge(e);
}

void OokDecoder::flush(TimeUs now) {
  if (estimating_) return;
  if (config_.centred_thresholds && have_event_ && now > t_last_) {
    // A silent stretch can end a run: L has decayed meanwhile (level_ itself stays at t_last_).
    const TimeUs dt = now - t_last_;
    const double decayed = level_ * (dt < static_cast<TimeUs>(kDecayTable)
                                         ? decay_[static_cast<std::size_t>(dt)]
                                         : std::exp(-alpha_per_us_ * static_cast<double>(dt)));
    decay_crossing(t_last_, level_, decayed, level_on_);
  }
  if (now >= deadline_) run_deadlines(now);
}

void OokDecoder::finish() {
  if (estimating_) finish_estimation(true);
  if (estimating_ || !have_event_) return;
  run_deadlines(t_last_);
  // Pending characters are decoded when their whole frame lies before the last event.
  while (mode_ == Mode::kInMessage && static_cast<double>(t_last_) >= phase_us_ + frame_bits_ * period_us_) {
    decode_current_char();
  }
}

std::vector<DecodedChar> OokDecoder::take_chars() {
  std::vector<DecodedChar> out;
  out.swap(chars_);
  return out;
}

std::string OokDecoder::text() const {
  std::string s;
  s.reserve(chars_.size());
  for (const auto& c : chars_) s.push_back(c.value);
  return s;
}

OokDecoder::Stats OokDecoder::stats() const noexcept {
  Stats s = stats_;
  s.bit_rate_hz = bit_rate_hz();
  s.bit_rate_estimated = rate_estimated_;
  s.theta_on = theta_on_;
  s.theta_off = theta_off_;
  return s;
}

std::vector<SignalSample> OokDecoder::trace() const {
  if (config_.trace_capacity == 0) return {};
  return {trace_.begin(), trace_.end()};
}

// ------------------------------------------------------------------------------------------
// Framing

int OokDecoder::run_class(double run_bits) const noexcept {
  const double r = std::round(run_bits);
  if (r <= 1.0) return 0;
  if (r >= 4.0) return kLongRun;
  return static_cast<int>(r) - 1;
}

bool OokDecoder::falling_between(double a, double b) const noexcept {
  for (std::size_t i = edges_.size(); i-- > 0;) {
    const auto t = static_cast<double>(edges_[i].t);
    if (t < a) return false;
    if (t <= b && edges_[i].dir < 0) return true;
  }
  return false;
}

int OokDecoder::state_at(double t) const noexcept {
  for (std::size_t i = edges_.size(); i-- > 0;) {
    if (static_cast<double>(edges_[i].t) <= t) return edges_[i].dir;
  }
  return state_ != 0 ? state_ : 1;
}

double OokDecoder::count_between(double a, double b, bool on) const noexcept {
  if (b <= a || bin_head_ < 0) return 0.0;
  const auto i0 = static_cast<std::int64_t>(std::floor((a - bin_origin_us_) / bin_width_us_));
  const auto i1 = static_cast<std::int64_t>(std::floor((b - bin_origin_us_) / bin_width_us_));
  const std::int64_t oldest = bin_head_ - static_cast<std::int64_t>(kBinCount) + 1;
  double sum = 0.0;
  for (std::int64_t i = std::max(i0, std::max<std::int64_t>(oldest, 0)); i <= std::min(i1, bin_head_); ++i) {
    const double lo = bin_origin_us_ + static_cast<double>(i) * bin_width_us_;
    const double overlap = std::min(b, lo + bin_width_us_) - std::max(a, lo);
    if (overlap <= 0.0) continue;
    sum += overlap / bin_width_us_ * bins_[static_cast<std::size_t>(i) % kBinCount][on ? 0 : 1];
  }
  return sum;
}

void OokDecoder::on_edge(const Edge& e) {
  if (e.dir > 0 || mode_ == Mode::kInMessage) return;
  // Length of the high run that this falling edge ends. The first edge of the stream, from the
  // unknown state, counts as the end of an idle line (a UART that powers up on an idle line):
  // a stream that starts inside a message then yields its remaining characters.
  // Likewise the first falling edge after the thresholds were re-learnt (centred mode).
  const bool joined = restart_;
  const bool first_edge = edges_.size() == 1 || joined;
  restart_ = false;
  const double high_bits =
      first_edge ? std::numeric_limits<double>::infinity()
                 : static_cast<double>(e.t - edges_[edges_.size() - 2].t) / period_us_;
  const bool new_message = high_bits > config_.idle_bits_for_start;
  if (mode_ == Mode::kSearch && !new_message) return;
  // A start found only because the stream (or the thresholds) began here is a guess until
  // kFramesToVerify frames in a row pass their checks (centred mode; see decode_current_char()).
  unverified_ = joined && config_.centred_thresholds;
  verified_ = 0;
  hunts_ = 0;
  start_message_at(e, high_bits, new_message);
}

void OokDecoder::start_message_at(const Edge& e, double high_bits, bool new_message) {
  if (new_message) ++stats_.messages;
  next_first_ = new_message;
  acquire_ = true;
  lead_run_ = std::isfinite(high_bits) ? run_class(high_bits) : kLongRun;
  history_ = 0xF;
  phase_us_ = static_cast<double>(e.t) - delay_[kFall][static_cast<std::size_t>(lead_run_)];
  last_phase_us_ = -1.0;
  mode_ = Mode::kInMessage;
  deadline_ = ceil_us(phase_us_ + (frame_bits_ + 1.5 + config_.resync_bits) * period_us_);
}

void OokDecoder::run_deadlines(TimeUs now) {
  while (deadline_ != kNever && now >= deadline_) {
    if (mode_ == Mode::kInMessage) {
      decode_current_char();
    } else {
      // kWaitStart: the line stayed high for idle_bits_for_end, the message is over.
      mode_ = Mode::kSearch;
      deadline_ = kNever;
    }
  }
}

void OokDecoder::collect_edges(double phase, Frame& f) const {
  const double T = period_us_;
  const double lo = phase - 1.0 * T;
  const double hi = phase + (frame_bits_ + 1.0) * T;
  std::size_t first = edges_.size();
  for (std::size_t i = edges_.size(); i-- > 0;) {
    if (static_cast<double>(edges_[i].t) < lo) break;
    first = i;
  }
  f.n = 0;
  f.state_before = first > 0 ? edges_[first - 1].dir : 1;
  double prev_tc = first > 0 ? static_cast<double>(edges_[first - 1].t) : -1e300;
  for (std::size_t i = first; i < edges_.size() && f.n < kMaxFrameEdges; ++i) {
    const Edge& e = edges_[i];
    const auto te = static_cast<double>(e.t);
    if (te > hi) break;
    const std::size_t d = dir_index(e.dir);
    double tc = te;
    if (config_.latency_equalizer) {
      // Decision feedback on the run length: the delay depends on the run the edge ends.
      const int r = run_class((te - prev_tc) / T);
      tc = te - delay_[d][static_cast<std::size_t>(r)];
      const int r2 = run_class((tc - prev_tc) / T);
      if (r2 != r) tc = te - delay_[d][static_cast<std::size_t>(r2)];
    }
    const auto n = static_cast<std::size_t>(f.n);
    f.t[n] = e.t;
    f.tc[n] = tc;
    f.dir[n] = e.dir;
    ++f.n;
    prev_tc = tc;
  }
}

void OokDecoder::sample_bits(double phase, Frame& f) const {
  const double T = period_us_;
  f.phase = phase;
  // Soft bits: fraction of each bit period in the high state, from the corrected edges.
  std::size_t j = 0;
  int s = f.state_before;
  double prev_tc = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < frame_bits_; ++k) {
    const double a = phase + k * T;
    const double b = a + T;
    double high = 0.0;
    double t0 = a;
    while (j < static_cast<std::size_t>(f.n)) {
      const double tcm = std::max(f.tc[j], prev_tc);  // corrections may reorder a glitch pair
      if (tcm > b) break;
      if (tcm > t0) {
        if (s > 0) high += tcm - t0;
        t0 = tcm;
      }
      s = f.dir[j];
      prev_tc = tcm;
      ++j;
    }
    if (s > 0) high += b - t0;
    const auto u = static_cast<std::size_t>(k);
    f.soft[u] = 2.0 * high / T - 1.0;
    f.bits[u] = f.soft[u] > 0.0 ? 1 : 0;
  }
  f.corrected = false;
  f.parity_ok = true;
  if (layout_.even_parity) {
    unsigned x = 0;
    for (int k = 1; k <= layout_.parity_index(); ++k) x ^= f.bits[static_cast<std::size_t>(k)];
    f.parity_ok = x == 0;
  }
}

void OokDecoder::bit_features(Frame& f) const {
  const double T = period_us_;
  for (int k = 0; k < frame_bits_; ++k) {
    const double a = f.phase + k * T;
    const double m = a + 0.5 * T;
    const double b = a + T;
    auto& x = f.feat[static_cast<std::size_t>(k)];
    x[0] = count_between(a, m, true);
    x[1] = count_between(m, b, true);
    x[2] = count_between(a, m, false);
    x[3] = count_between(m, b, false);
  }
}

void OokDecoder::correct_parity(Frame& f) const {
  if (f.parity_ok || !layout_.even_parity || !config_.parity_correction) return;
  // Flip the bit that is least sure: small Schmitt margin, or event counts unusual for the
  // value decided in its context (the bit, the three before it and the next).
  const double floor_dev = std::max(1.0, 0.1 * count_scale_);
  int best = 1;
  double best_score = -1e300;
  for (int k = 1; k <= layout_.parity_index(); ++k) {
    const auto u = static_cast<std::size_t>(k);
    double score = 1.0 - std::abs(f.soft[u]);
    const unsigned ctx = context_of(f, k);
    const ContextStats& cs = context_[ctx];
    if (cs.n >= 16 && config_.anomaly_weight > 0.0) {
      double e = 0.0;
      const bool one = f.bits[u] != 0;
      for (int q = 0; q < kFeatures; ++q) {
        const auto uq = static_cast<std::size_t>(q);
        const double z = (f.feat[u][uq] - cs.mean[uq]) / std::max(cs.dev[uq], floor_dev);
        const bool on_feature = q < 2;
        // Evidence for the other value: fewer events of the decided polarity, more of the other.
        e += std::max(0.0, (on_feature == one) ? -z : z);
      }
      score += config_.anomaly_weight * std::min(e, 8.0);
    }
    if (score > best_score) {
      best_score = score;
      best = k;
    }
  }
  f.bits[static_cast<std::size_t>(best)] ^= 1U;
  f.corrected = true;
}

unsigned OokDecoder::context_of(const Frame& f, int k) const noexcept {
  // Bits k-3 .. k+1: older bits come from the previous frame, the bit after the frame is the
  // next start bit (0).
  unsigned ctx = 0;
  for (int j = k - 3; j <= k + 1; ++j) {
    unsigned b = 0;
    if (j < 0) {
      b = (history_ >> (-j - 1)) & 1U;
    } else if (j < frame_bits_) {
      b = f.bits[static_cast<std::size_t>(j)];
    }
    ctx = (ctx << 1U) | b;
  }
  return ctx;
}

int OokDecoder::match_edge(const Frame& f, double t_boundary, int dir) const noexcept {
  double best = 0.5 * period_us_;
  int bi = -1;
  for (int i = 0; i < f.n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (f.dir[u] != dir) continue;
    const double r = std::abs(f.tc[u] - t_boundary);
    if (r < best) {
      best = r;
      bi = i;
    }
  }
  return bi;
}

double OokDecoder::evaluate(double phase0, Frame& f) const {
  const double T = period_us_;
  collect_edges(phase0, f);
  // Phase: search around the start for the best total margin, then centre on the edges.
  double phase = phase0;
  const double range = acquire_ ? config_.phase_search_bits : 0.0;
  if (range > 0.0) {
    double best_score = -1e300;
    const int steps = static_cast<int>(std::floor(range * 16.0 + 1e-9));
    for (int i = -steps; i <= steps; ++i) {
      const double o = i / 16.0;
      sample_bits(phase0 + o * T, f);
      double score = -0.5 * std::abs(o) + (f.parity_ok ? 0.5 : 0.0);
      for (int k = 0; k < frame_bits_; ++k) score += std::abs(f.soft[static_cast<std::size_t>(k)]);
      if (score > best_score) {
        best_score = score;
        phase = phase0 + o * T;
      }
    }
  }
  sample_bits(phase, f);
  if (config_.refine_phase) {
    double sum = 0.0;
    int count = 0;
    int prev = 1;
    for (int k = 0; k < frame_bits_; ++k) {
      const int bit = f.bits[static_cast<std::size_t>(k)];
      if (bit == prev) continue;
      prev = bit;
      const int i = match_edge(f, phase + k * T, bit != 0 ? 1 : -1);
      if (i < 0) continue;
      sum += f.tc[static_cast<std::size_t>(i)] - (phase + k * T);
      ++count;
    }
    if (count > 0) sample_bits(phase + std::clamp(sum / count, -0.25 * T, 0.25 * T), f);
  }
  // Frame score: total margin plus the framing checks.
  double score = 0.0;
  for (int k = 0; k < frame_bits_; ++k) score += std::abs(f.soft[static_cast<std::size_t>(k)]);
  if (f.bits[0] == 0) score += 1.5;
  for (int k = layout_.first_stop_index(); k < frame_bits_; ++k) {
    if (f.bits[static_cast<std::size_t>(k)] != 0) score += 1.5;
  }
  if (f.parity_ok) score += 2.0;
  return score;
}

void OokDecoder::decode_current_char() {
  const double T = period_us_;
  const double pred = phase_us_;
  // Candidates: the predicted phase and the start edges near it.
  const double reach = config_.resync_bits * T;
  const double delay_start = config_.latency_equalizer ? delay_[kFall][static_cast<std::size_t>(lead_run_)] : 0.0;
  Frame f;
  double best = evaluate(pred, f);
  for (std::size_t i = edges_.size(); i-- > 0;) {
    const Edge& e = edges_[i];
    const double tc = static_cast<double>(e.t) - delay_start;
    if (tc < pred - reach) break;
    if (e.dir > 0 || tc > pred + reach || std::abs(tc - pred) < 0.05 * T) continue;
    Frame g;
    const double score = evaluate(tc, g) - std::abs(tc - pred) / T;
    if (score > best) {
      best = score;
      f = g;
    }
  }
  bit_features(f);
  correct_parity(f);

  // No edge anywhere near the frame: the LED is gone (or off); back to the message search.
  if (f.n == 0) {
    mode_ = Mode::kSearch;
    deadline_ = kNever;
    return;
  }

  DecodedChar ch = decode_frame(std::span<const std::uint8_t>(f.bits.data(), static_cast<std::size_t>(frame_bits_)),
                                config_.framing, static_cast<TimeUs>(std::llround(f.phase)));
  ch.parity_ok = f.parity_ok;
  ch.corrected = f.corrected;
  ch.first_in_message = next_first_;
  double conf = 1.0;
  for (int k = 0; k < frame_bits_; ++k) {
    const auto u = static_cast<std::size_t>(k);
    conf = std::min(conf, std::abs(f.soft[u]));
    ch.soft[u] = static_cast<float>(f.soft[u]);
  }
  ch.confidence = static_cast<float>(conf);
  // A frame that is only idle line: a short low glitch read as the start bit and then nothing
  // but high line, which frames as DEL (0x7F). A real DEL holds its start bit low for the whole
  // bit (soft ≈ −1, or a little above when the falling edge is detected late); a glitch (the LED
  // leaving the region at the end of a stream, an event burst on an idle line) holds it for less
  // than half of it. Not a character: not emitted.
  const bool idle_glitch = ch.value == '\x7F' && f.soft[0] > 0.0;
  const bool clean = ch.start_ok && f.parity_ok && ch.stop_ok && !idle_glitch;
  if (config_.centred_thresholds && !unverified_) {
    // Two failed frames in a row while locked: the clock slipped onto a data edge (a bit error
    // moved a start edge). Treat the lock as a guess again, so that this frame re-frames.
    bad_run_ = clean ? 0 : bad_run_ + 1;
    if (bad_run_ >= 2) {
      unverified_ = true;
      verified_ = 0;
      bad_run_ = 0;
    }
  }
  if (unverified_ && !clean) {
    // Joined mid-stream and this frame fails its checks: the start edge we locked on was a data
    // edge. Nothing of it is emitted; hunt again from the next falling edge after that start.
    const double after = f.phase + 0.5 * T;
    for (std::size_t i = 0; i < edges_.size(); ++i) {
      if (edges_[i].dir < 0 && static_cast<double>(edges_[i].t) > after) {
        if (++hunts_ > kMaxHunts) break;
        // The same message, re-framed: its first emitted character stays the first of it.
        const bool first = next_first_;
        start_message_at(edges_[i], std::numeric_limits<double>::infinity(), false);
        next_first_ = first;
        return;
      }
    }
    hunts_ = 0;
    mode_ = Mode::kSearch;
    restart_ = true;
    deadline_ = kNever;
    return;
  }
  if (unverified_ && ++verified_ >= kFramesToVerify) unverified_ = false;
  if (clean) hunts_ = 0;
  if (idle_glitch) {
    // Keep the clock logic below (the line is idle now) but emit and learn nothing.
    acquire_ = false;
  } else {
    next_first_ = false;
    acquire_ = false;
    ++stats_.chars;
    stats_.bits += static_cast<std::uint64_t>(frame_bits_);
    if (!ch.start_ok) ++stats_.start_errors;
    if (!ch.parity_ok) ++stats_.parity_errors;
    if (!ch.stop_ok) ++stats_.stop_errors;
    if (ch.corrected) ++stats_.corrected;
    learn(f);
    if (ch.start_ok && (ch.parity_ok || ch.corrected) && ch.stop_ok) {
      // (a frame that fails its checks tells little about the bit period)
      if (last_phase_us_ >= 0.0) {
        const double p = (f.phase - last_phase_us_) / frame_bits_;
        if (std::abs(p - period_us_) < 0.1 * period_us_) {
          period_us_ += config_.period_gain * (p - period_us_);
          period_us_ = std::clamp(period_us_, 0.95 * nominal_period_us_, 1.05 * nominal_period_us_);
        }
      }
    }
    chars_.push_back(ch);
  }
  for (int k = 0; k < frame_bits_; ++k) history_ = (history_ << 1U) | f.bits[static_cast<std::size_t>(k)];
  history_ &= 0xFU;

  // Trailing high run of this frame (stop bits and any 1s before them).
  int trailing = 0;
  for (int k = frame_bits_ - 1; k >= 0 && f.bits[static_cast<std::size_t>(k)] != 0; --k) ++trailing;

  // Next start bit: the falling edge nearest the predicted phase.
  const double next = f.phase + frame_bits_ * period_us_;
  const auto lead = static_cast<std::size_t>(run_class(trailing));
  double best_err = 0.5 * T;
  bool found = false;
  for (std::size_t i = edges_.size(); i-- > 0;) {
    const Edge& e = edges_[i];
    const auto te = static_cast<double>(e.t);
    if (te < next - 1.5 * T) break;
    if (e.dir > 0) continue;
    const double tc = te - (config_.latency_equalizer ? delay_[kFall][lead] : 0.0);
    if (std::abs(tc - next) < std::abs(best_err)) {
      best_err = tc - next;
      found = true;
    }
  }
  lead_run_ = static_cast<int>(lead);
  if (found) {
    phase_us_ = next + config_.phase_gain * best_err;
    last_phase_us_ = f.phase;
  } else if (!falling_between(next - 0.5 * T, next + 1.5 * T) && state_at(next + 1.5 * T) > 0) {
    // The line stays high well past the stop bits: a late start bit (UART allows idle time
    // between characters) or the end of the message. A start bit only slightly late is left
    // to the candidate search of the next decision instead (a glitch there must not re-anchor
    // the clock on a data edge).
    mode_ = Mode::kWaitStart;
    last_phase_us_ = -1.0;
    TimeUs t_rise = t_first_;
    for (std::size_t i = edges_.size(); i-- > 0;) {
      const auto te = static_cast<double>(edges_[i].t);
      if (te <= next + 1.5 * T) {
        if (edges_[i].dir > 0) t_rise = edges_[i].t;
        break;
      }
      if (edges_[i].dir < 0 && i > 0 && static_cast<double>(edges_[i - 1].t) <= next + 1.5 * T) {
        // That start bit has already arrived while this frame was pending.
        const double high_bits = static_cast<double>(edges_[i].t - edges_[i - 1].t) / T;
        start_message_at(edges_[i], high_bits, high_bits > config_.idle_bits_for_start);
        return;
      }
    }
    deadline_ = ceil_us(static_cast<double>(t_rise) + config_.idle_bits_for_end * T);
    return;
  } else {
    ++stats_.resync_misses;
    phase_us_ = next;
    last_phase_us_ = f.phase;
  }
  deadline_ = ceil_us(phase_us_ + (frame_bits_ + 1.5 + config_.resync_bits) * period_us_);
}

void OokDecoder::learn(const Frame& f) {
  const double T = period_us_;
  // Edge delays per (direction, run before the edge), decision-directed.
  if (config_.latency_equalizer) {
    int prev = 1;
    int prev_k = -lead_run_ - 1;  // the high run before the start bit
    bool any = false;
    for (int k = 0; k < frame_bits_; ++k) {
      const int bit = f.bits[static_cast<std::size_t>(k)];
      if (bit == prev) continue;
      const int run = k == 0 ? lead_run_ : run_class(k - prev_k);
      prev = bit;
      prev_k = k;
      const int want = bit != 0 ? 1 : -1;
      const double tb = f.phase + k * T;
      const int i = match_edge(f, tb, want);
      if (i < 0) continue;
      const std::size_t d = dir_index(want);
      const auto r = static_cast<std::size_t>(run);
      const double measured = static_cast<double>(f.t[static_cast<std::size_t>(i)]) - tb;
      const double innov = std::clamp(measured - delay_[d][r], -0.4 * T, 0.4 * T);
      ++delay_n_[d][r];
      const double w = std::max(config_.latency_beta, 1.0 / static_cast<double>(delay_n_[d][r] + 1));
      delay_[d][r] += w * innov;
      any = true;
    }
    if (any) {
      // Gauge: delays are relative to the phase; keep the mean of the learnt entries at zero.
      double sum = 0.0;
      int n = 0;
      for (std::size_t d = 0; d < 2; ++d) {
        for (std::size_t r = 0; r < 4; ++r) {
          if (delay_n_[d][r] > 0) {
            sum += delay_[d][r];
            ++n;
          }
        }
      }
      const double mean = sum / n;
      for (std::size_t d = 0; d < 2; ++d) {
        for (std::size_t r = 0; r < 4; ++r) {
          if (delay_n_[d][r] > 0) delay_[d][r] -= mean;
        }
      }
    }
  }

  // Event-count statistics per context, from frames that passed their checks as received.
  bool clean = f.parity_ok && f.bits[0] == 0;
  for (int k = layout_.first_stop_index(); k < frame_bits_; ++k) clean = clean && f.bits[static_cast<std::size_t>(k)] != 0;
  if (!clean) return;
  for (int k = 0; k < frame_bits_; ++k) {
    const auto u = static_cast<std::size_t>(k);
    double total = 0.0;
    for (const double x : f.feat[u]) total += x;
    count_scale_ += (count_scale_ == 0.0 ? 1.0 : 0.01) * (total - count_scale_);
    const unsigned ctx = context_of(f, k);
    ContextStats& cs = context_[ctx];
    ++cs.n;
    const double w = std::max(config_.context_beta, 1.0 / static_cast<double>(cs.n));
    for (std::size_t q = 0; q < static_cast<std::size_t>(kFeatures); ++q) {
      const double dx = f.feat[u][q] - cs.mean[q];
      cs.mean[q] += w * dx;
      cs.dev[q] += w * (std::abs(dx) - cs.dev[q]);
    }
  }
}

// ------------------------------------------------------------------------------------------
// Bit-rate estimation

void OokDecoder::estimator_event(TimeUs t, int sigma) {
  est_events_.push_back(PolarityEvent{t, static_cast<std::int8_t>(sigma)});
  // Rate-free detector: EMA over events (not time) with hysteresis.
  constexpr double kLambda = 1.0 / 16.0;
  constexpr double kHyst = 0.6;
  est_level_ += kLambda * (sigma - est_level_);
  int flip = 0;
  if (est_state_ >= 0 && est_level_ < -kHyst) flip = -1;
  if (est_state_ <= 0 && est_level_ > kHyst) flip = 1;
  if (flip != 0) {
    est_state_ = flip;
    est_edges_.push_back(t);
  }
  if (est_edges_.size() >= config_.estimation_edges || (est_events_.full() && est_edges_.size() >= 16)) {
    finish_estimation(false);
  }
}

void OokDecoder::finish_estimation(bool final) {
  // Same-direction edge intervals are whole multiples (>= 2) of the bit period; the latency of
  // an edge mostly cancels between two edges of the same direction.
  std::vector<double> iv;
  iv.reserve(est_edges_.size());
  for (std::size_t i = 2; i < est_edges_.size(); ++i) {
    const auto d = static_cast<double>(est_edges_[i] - est_edges_[i - 2]);
    if (d > 0.0) iv.push_back(d);
  }
  double best_t = 0.0;
  if (iv.size() >= 8) {
    const double t_min = 1e6 / config_.max_bit_rate_hz;
    const double t_max = 1e6 / config_.min_bit_rate_hz;
    constexpr double kStep = 1.002;
    std::vector<std::pair<double, double>> scores;
    double max_score = -1e300;
    for (double T = t_min; T <= t_max; T *= kStep) {
      double s = 0.0;
      for (const double d : iv) {
        const double x = d / T;
        if (x < 1.5) {
          s -= 1.0;
        } else if (x <= 16.5) {
          s += std::cos(2.0 * std::numbers::pi * x);
        }
      }
      scores.emplace_back(T, s);
      max_score = std::max(max_score, s);
    }
    if (max_score > 0.25 * static_cast<double>(iv.size())) {
      // Largest period with a near-maximal score (its integer fractions score as well).
      for (auto it = scores.rbegin(); it != scores.rend(); ++it) {
        if (it->second >= 0.8 * max_score) {
          auto jt = it;  // climb to the local maximum below this point
          while (std::next(jt) != scores.rend() && std::next(jt)->second >= jt->second) ++jt;
          best_t = jt->first;
          break;
        }
      }
      // Least-squares refinement: T = sum(n d) / sum(n^2) over well-fitting intervals.
      for (int iter = 0; iter < 3; ++iter) {
        double num = 0.0;
        double den = 0.0;
        for (const double d : iv) {
          const double n = std::round(d / best_t);
          if (n < 2.0 || n > 16.0 || std::abs(d / best_t - n) > 0.3) continue;
          num += n * d;
          den += n * n;
        }
        if (den > 0.0) best_t = num / den;
      }
    }
  }
  est_edges_.clear();
  if (best_t <= 0.0 && !final) return;  // not estimable yet: keep collecting (the buffer slides)
  if (best_t <= 0.0) return;
  estimating_ = false;
  rate_estimated_ = true;
  start_rate(best_t, est_events_.empty() ? 0 : est_events_.front().t);
  // Replay the buffered events through the decoder.
  for (const PolarityEvent& e : est_events_) process_event(e.t, e.polarity);
  est_events_.clear();
}

}  // namespace evlink::estimator
