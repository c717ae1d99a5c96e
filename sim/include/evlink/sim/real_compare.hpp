// Sim-to-real comparison of region-pooled beacon streams (issue 7, docs/sim-to-real.md).
//
// The reference recordings (Wang et al. 2022, shared/data/wang2022) hold only `t_us,p` events
// summed over a small box around the beacon. To compare like with like, the scenario is emulated
// (make_emulator over SceneSource, scenario.emulator_config) and its events are pooled over a
// box of region_px × region_px pixels centred on the pixel holding the transmitter's true
// centre. The box size is inferred from the recordings, not documented by their authors: no
// timestamp carries more than 7 events but many carry exactly 7 (one row of 7 pixels read out
// together), and at 3125 bit/s no quarter-bit bin holds more than 49 = 7 × 7 events.
//
// Both streams are then measured over the same span: `bits` bit periods from the start of the
// message (the recordings start inside the message; the emulated stream is cut at the end of
// its lead-in), with the same statistics and the same decoder configuration.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/estimator/ook_decoder.hpp"
#include "evlink/sim/scenario.hpp"

namespace evlink::sim {

/// What is measured on a pooled stream over [t0, t0 + bits · T).
struct PooledStreamStats {
  double span_s = 0.0;                 ///< analysed span (s)
  std::uint64_t events = 0;            ///< events in the span
  double event_rate_eps = 0.0;         ///< events / span (events/s)
  double events_per_bit = 0.0;         ///< events / bits
  double on_off_ratio = 0.0;           ///< ON events / OFF events (0 when no OFF event)
  /// Events per quarter-bit bin: percentiles 10, 25, 50, 75, 90, 99 and the mean (events).
  std::array<double, 6> quarter_bin_percentiles{};
  double quarter_bin_mean = 0.0;
  double quarter_bin_empty_fraction = 0.0;  ///< bins without an event (fraction)
  /// The decoder's signal L (units of L, each event adds ±contrast with its leak): the 99th and
  /// 1st percentiles over all events ("peak levels"), and the adaptive thresholds at the end.
  double level_p99 = 0.0;
  double level_p01 = 0.0;
  double theta_on = 0.0;
  double theta_off = 0.0;
  std::size_t sent_chars = 0;          ///< whole characters in the span
  std::size_t decoded_chars = 0;
  double character_accuracy = 0.0;     ///< 1 − CER against the sent characters (fraction)
  double bit_accuracy = 0.0;           ///< 1 − BER (fraction)
  std::string decoded;                 ///< decoded text
};

/// Curves of one pooled stream for the comparison plots (docs/sim-to-real.md, `compare-real
/// --plots`), over the same span as PooledStreamStats.
struct PooledProfiles {
  /// Event rate in consecutive quarter-bit bins from t0 (events/s), 4 · bits values.
  std::vector<double> rate_eps;
  /// Share of quarter-bit bins holding k events, k = 0 .. size − 1 (fraction; sums to 1).
  std::vector<double> bin_histogram;
  /// Share of bits holding [k·w, (k + 1)·w) events, w = bit_histogram_width (fraction; sums to 1).
  std::vector<double> bit_histogram;
  int bit_histogram_width = 1;  ///< events per class of bit_histogram (about 50 classes)
  /// Mean events of the edge's own polarity (ON after a rise, OFF after a fall) per eighth of a
  /// bit, around isolated edges (the two bits before equal, the four from the edge on equal), from
  /// one bit before the edge to four after it (kEdgeBins values): [0] rises, [1] falls.
  static constexpr int kEdgeBinsPerBit = 8;
  static constexpr int kEdgeBins = 5 * kEdgeBinsPerBit;
  std::array<std::vector<double>, 2> edge_profile;
  std::array<std::size_t, 2> edge_count{};  ///< isolated rises and falls averaged
};

/// The curves of `events` (time-sorted) over [t0_us, t0_us + bits · T); `line` holds the line
/// level (1 = LED on) of each bit of the span from t0 (it may be shorter: edges are looked for
/// where it is defined).
[[nodiscard]] PooledProfiles pooled_profiles(std::span<const estimator::PolarityEvent> events, TimeUs t0_us,
                                             double bit_rate_hz, std::size_t bits, std::span<const std::uint8_t> line);

/// The bit rate a pooled stream actually carries (bit/s), near `nominal_hz`: the recordings'
/// transmitter and camera clocks differ by a few hundred ppm, which over a whole message shifts
/// the bit grid by bits and would smear every per-bit statistic. The rate is the one, within
/// ±max_ppm of the nominal rate, whose bit grid from t0 puts the most events of the right
/// polarity in the first half bit after each edge of `line` (the sent bits from t0).
[[nodiscard]] double estimate_bit_rate(std::span<const estimator::PolarityEvent> events, TimeUs t0_us,
                                       double nominal_hz, std::span<const std::uint8_t> line, double max_ppm = 3000.0);

/// Options of compare_real() and its parts.
struct RealCompareConfig {
  std::size_t bits = 0;        ///< bit periods analysed; 0 = the whole message (bits, ≥ 0)
  int region_px = 7;           ///< side of the pooling box (px), odd, [1, 63]
  bool true_bit_rate = true;   ///< give the decoder the transmitter's bit rate (else it estimates)
  void validate() const;
};

/// Measures `events` (time-sorted) over [t0_us, t0_us + bits · 1e6 / bit_rate_hz). `sent` is the
/// message: its first bits / bits_per_char characters are what the span carries.
[[nodiscard]] PooledStreamStats measure_pooled(std::span<const estimator::PolarityEvent> events, TimeUs t0_us,
                                               double bit_rate_hz, std::size_t bits, const std::string& sent,
                                               estimator::OokDecoder::Config decoder);

/// Start of the first complete message in a pooled stream (µs): the start bit of the first
/// character the decoder marks first_in_message after an idle line seen in the stream (a stream
/// that starts inside a message, as both recordings do, yields that message's tail first).
/// Returns the first event's time when no such character exists.
[[nodiscard]] TimeUs find_message_start(std::span<const estimator::PolarityEvent> events,
                                        estimator::OokDecoder::Config decoder);

/// Pooled box of transmitter 0 at t = 0 (centre pixel ± region_px / 2), clipped to the sensor.
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  ///< inclusive bounds (px)
  [[nodiscard]] bool contains(int x, int y) const noexcept { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};
[[nodiscard]] PixelBox beacon_box(const Scenario& scenario, int region_px);

/// Emulates the scenario up to end_us and returns the events of the pooling box (p: +1 / −1).
[[nodiscard]] std::vector<estimator::PolarityEvent> simulate_pooled(const Scenario& scenario, TimeUs end_us,
                                                                    int region_px);

/// Start of transmitter 0's first message (µs; the end of its lead-in).
[[nodiscard]] double first_message_start_us(const Scenario& scenario);

struct RealComparison {
  double bit_rate_hz = 0.0;
  std::size_t bits = 0;
  PixelBox box;
  TimeUs real_t0_us = 0;   ///< analysed span of the recording starts here (µs)
  TimeUs sim_t0_us = 0;    ///< and of the emulated stream here (µs)
  /// The recording's bit rate as measured by estimate_bit_rate() (bit/s): its span, statistics
  /// and curves use it (the emulated stream runs at the nominal rate, exactly); both decoders are
  /// given the nominal rate.
  double real_bit_rate_hz = 0.0;
  PooledStreamStats real;
  PooledStreamStats sim;
  PooledProfiles real_profiles;  ///< the curves of both streams, for plots
  PooledProfiles sim_profiles;
};

/// The whole comparison: the real stream is analysed from find_message_start() at its measured
/// bit rate (estimate_bit_rate), the emulated one from the commanded start of its first message
/// at the nominal rate, over the same number of bits, with the scenario's decoder configuration
/// (and, with true_bit_rate, the transmitter's nominal bit rate given to the decoder).
[[nodiscard]] RealComparison compare_real(const Scenario& scenario,
                                          std::span<const estimator::PolarityEvent> real_events,
                                          const RealCompareConfig& config);

/// One statistic, real and emulated; `banded` ones are held within a factor of the real value.
struct ComparedStatistic {
  std::string name;
  std::string unit;
  double real = 0.0;
  double sim = 0.0;
  bool banded = false;
};
[[nodiscard]] std::vector<ComparedStatistic> compared_statistics(const RealComparison& c);

/// True when sim / real lies in [1 / factor, factor] (both 0 counts as inside).
[[nodiscard]] bool within_factor(double real, double sim, double factor) noexcept;

}  // namespace evlink::sim
