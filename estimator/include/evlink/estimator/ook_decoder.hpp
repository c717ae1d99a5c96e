// Streaming OOK demodulator and UART framer for a blinking LED seen by an event camera.
//
// Signal model: Wang, Ng, Henderson, Mahony, "Smart Visual Beacons with Asynchronous Optical
// Communications using Event Cameras", IROS 2022, eq. (1): a leaky integrator of the signed
// events pooled over the LED region,
//
//     dL/dt = -alpha L(t) + sum_i c sigma_i delta(t - t_i)
//     L_i   = exp(-alpha (t_i - t_{i-1})) L_{i-1} + c sigma_i,      alpha = 2 pi f_b corner_fraction
//
// followed by a Schmitt trigger: state +1 (LED on) when L > theta_on, -1 when L < theta_off.
// Here theta_on = kappa A+, theta_off = kappa A-, with A+/- exponential moving averages of the
// per-run extrema of L (beta), or fixed values. The framing (framing.hpp) follows the same paper:
// a message starts at the first falling edge after more than `idle_bits_for_start` bit periods
// of high line, and every character resynchronises on its start bit.
//
// Time is integer µs in this interface; seconds (as double µs) only inside the model.
//
// On top of that, this library's own design (not in the paper; measured on the public recordings,
// see tests/estimator/estimator/ook_decoder_test.cpp):
// - Majority sampling: a bit's soft value is 2 (time high / T) - 1 over the whole bit period of
//   the Schmitt state, not one sample at the bit centre; |soft| is the bit's margin.
// - Edge-latency equaliser: a transition's Schmitt edge lags it by a delay that depends on the
//   direction and on the length of the run it ends (pixel refractory period after the previous
//   burst, integrator memory): at 3125 bit/s the falling edge after a lone 1 comes ~0.45 bit
//   later than the one after a long run of 1s. A table delay[dir][run 1, 2, 3, 4+] learnt from the
//   decided characters (decision-directed EMA, mean kept at 0) is subtracted from every edge.
// - Timing recovery: each character's phase is a PLL blend of the prediction (previous phase +
//   bits_per_char T) and the measured start edge, re-centred on the mean residual of all its
//   edges; the bit period is an EMA of the spacing of good characters. Start edges within
//   resync_bits of the prediction are tried as candidates and the frame with the best score
//   (margins + start/stop/parity checks - distance) wins; a start bit late by more than 1.5 bits
//   (idle time between characters) re-anchors the clock. The first character of a message gets
//   a phase search of +/- phase_search_bits.
// - Parity-guided correction: when the even parity fails, the data or parity bit that is least
//   sure is flipped (DecodedChar::corrected). "Least sure" combines the Schmitt margin with an
//   event-count anomaly: per context (the bit, the three before it and the next) the mean and
//   spread of the ON and OFF counts in each half of a bit are learnt from clean frames, and a bit
//   whose counts are unusual for the value decided is suspect. This catches a lone 0 after a
//   long run of 0s and a 1, which the pixels (still catching up with the rising edge) show only
//   as a pause of the ON events and which no threshold on L can see.
// - Bit-rate estimation (bit_rate_hz = 0): edges of a rate-free detector (an EMA over events,
//   not time) over a warm-up buffer give the period as the largest near-best fundamental of the
//   same-direction edge intervals (a cosine comb over a log grid), refined by least squares; the
//   buffered events are then replayed, so nothing is lost. The framer then tracks the period.
// - The first edge of a stream, from the unknown state, counts as the end of an idle line (a
//   UART powering up on an idle line), so a stream that starts mid-message yields its remaining
//   characters.
// - Centred thresholds (Config::centred_thresholds, off by default, on in the Pipeline): the
//   hysteresis is centred between the two mean run extrema and edges are found where the
//   continuous L(t) crosses a threshold between events (and at flush ticks). The region events
//   of a moving LED seen by slow pixels (emulated EVK4, 1–10 kHz) are mostly ON events while it
//   is lit and almost none while it is off, so L swings between 0 and A+ and the symmetric
//   thresholds never see a short 0. In this mode a stream may be joined mid-message: the first
//   falling edge may start a message, but that lock is verified by two clean frames in a row;
//   failed frames of an unverified lock are dropped and re-framed from the next falling edge.
//   Two guards keep the thresholds off the levels L settles at in long runs, which a bright LED
//   (very bright pixel response, slow OFF relaxation) otherwise puts them across:
//   (a) a rising edge needs ON events: their own leaky integral L_on must reach half the
//       hysteresis band, so L returning to 0 after a long OFF tail (theta_on < 0) is no edge;
//   (b) the provisional off threshold (a run swinging past the learnt A+) stays below the level
//       long on runs hold, less the half-width, so the ON burst after a long dark run does not
//       lift it to where L settling to the lit level reads as a falling edge.
//   A third keeps the first start bit: (c) at the first fall after the start or a re-learn (no
//       off run seen yet) the upper threshold is centred like the provisional off one, on the
//       run just ended and an off level of 0; left at initial_threshold, far below the L of a
//       lit idle line, the ON events the pixels still fire after the light fell undid the fall.
// - A frame that is only idle line (a glitch read as a start bit, framing as DEL with the start
//   bit low for less than half a bit; e.g. at the end of a stream) is not a character.
// Hot path per event: one exp (skipped for equal timestamps; shared by L and L_on), a few
// compares and a count-bin update; no allocation (edges, counts, bin minima of L and the trace
// live in fixed-capacity rings).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/estimator/circular_buffer.hpp"
#include "evlink/estimator/framing.hpp"

namespace evlink::estimator {

/// One event of a region-pooled stream: time and signed polarity (+1 ON, -1 OFF).
struct PolarityEvent {
  TimeUs t = 0;              ///< timestamp (µs)
  std::int8_t polarity = 0;  ///< +1 ON, -1 OFF
};

/// One point of the demodulator's signal trace (for plots and debugging).
struct SignalSample {
  TimeUs t = 0;            ///< event time (µs)
  float level = 0.0F;      ///< L after the event (each event adds +/- c)
  float theta_on = 0.0F;   ///< upper threshold in force
  float theta_off = 0.0F;  ///< lower threshold in force
  std::int8_t state = 0;   ///< Schmitt state after the event: +1 on, -1 off, 0 not yet known
};

namespace detail {
/// A Schmitt-trigger state change (internal to OokDecoder).
struct OokEdge {
  TimeUs t = 0;
  std::int8_t dir = 0;  ///< +1 rising, -1 falling
};
}  // namespace detail

class OokDecoder {
 public:
  struct Config {
    // ---- signal model (eq. (1)) ----
    double bit_rate_hz = 0.0;            ///< f_b (bit/s); 0 = estimate from the edge intervals
    FrameFormat framing = FrameFormat::kUart7E2MsbFirst;
    double contrast = 0.1;               ///< c: step of L per event
    double corner_fraction = 1.0 / 3.0;  ///< alpha = 2 pi f_b corner_fraction (rad/s)

    // ---- Schmitt trigger ----
    bool adaptive_thresholds = true;     ///< theta = kappa * EMA of run extrema; else fixed
    double kappa = 0.2;                  ///< adaptive threshold as a fraction of the mean peak
    double peak_ema_beta = 0.05;         ///< EMA weight of one run extremum
    double min_threshold = 0.25;         ///< floor of |theta| in adaptive mode (units of L)
    double initial_threshold = 0.5;      ///< |theta| until the first edge in adaptive mode (units
                                         ///< of L): keeps noise from setting the first state
    double theta_on = 1.5;               ///< fixed upper threshold (units of L), > 0
    double theta_off = -1.0;             ///< fixed lower threshold (units of L), < 0
    /// Adaptive thresholds centred on the middle of the mean run extrema (A+ + A-)/2 with
    /// half-width kappa (A+ - A-)/2, and edges found where the continuous L(t) crosses them
    /// between events. Same as the paper's thresholds for a balanced ON/OFF signal (A- = -A+);
    /// needed for one that is mostly ON events (see the file comment). Off by default (the public
    /// recordings decode best with the paper's thresholds); the tracked Pipeline turns it on.
    bool centred_thresholds = false;

    // ---- framing ----
    double idle_bits_for_start = 12.0;   ///< high line longer than this (bits) before a message
    double idle_bits_for_end = 30.0;     ///< high line longer than this (bits) ends a message

    // ---- demodulator refinements ----
    bool latency_equalizer = true;       ///< learn and remove per-(direction, run) edge delays
    double latency_beta = 0.05;          ///< EMA weight of one edge in the delay table
    double phase_gain = 0.5;             ///< PLL: weight of the measured start edge (0..1]
    double period_gain = 0.02;           ///< EMA weight of one character in the bit period
    bool refine_phase = true;            ///< re-centre each character on all of its edges
    bool parity_correction = true;       ///< flip the weakest bit when parity fails
    double anomaly_weight = 0.5;         ///< weight of the event-count anomaly in choosing that bit
    double context_beta = 0.05;          ///< EMA weight of one bit in the count statistics
    double phase_search_bits = 0.375;    ///< phase search range (bits) for a message's first char
    double resync_bits = 1.25;           ///< start edges tried this far (bits) from the prediction

    // ---- bit-rate estimation (bit_rate_hz == 0) ----
    std::size_t estimation_edges = 96;       ///< rate-free edges to collect before estimating
    std::size_t estimation_buffer = 1 << 16; ///< events held (and replayed) while estimating
    double min_bit_rate_hz = 20.0;           ///< search range of the estimate (bit/s)
    double max_bit_rate_hz = 100000.0;

    // ---- diagnostics ----
    std::size_t trace_capacity = 0;      ///< keep the last N signal samples (0 = none)
    std::size_t trace_every = 1;         ///< one trace sample per this many events
    std::size_t edge_capacity = 256;     ///< edge ring size (edges kept for framing)
  };

  struct Stats {
    std::uint64_t events = 0;          ///< events accepted
    std::uint64_t edges = 0;           ///< Schmitt-trigger state changes
    std::uint64_t messages = 0;        ///< message starts found (idle line, or the stream start)
    std::uint64_t chars = 0;           ///< characters decoded
    std::uint64_t bits = 0;            ///< frame bits decided (chars * bits per char)
    std::uint64_t start_errors = 0;    ///< characters whose start bit read 1
    std::uint64_t parity_errors = 0;   ///< characters whose parity failed as received
    std::uint64_t stop_errors = 0;     ///< characters with a stop bit read 0
    std::uint64_t corrected = 0;       ///< characters repaired by parity-guided correction
    std::uint64_t resync_misses = 0;   ///< characters with no start edge near the prediction while
                                       ///< the line was low (clock free-runs)
    double bit_rate_hz = 0.0;          ///< current bit-rate estimate (bit/s), 0 while unknown
    bool bit_rate_estimated = false;   ///< the bit rate came from the estimator
    double theta_on = 0.0;             ///< thresholds in force
    double theta_off = 0.0;
  };

  using TraceCallback = std::function<void(const SignalSample&)>;

  /// Default configuration (bit rate estimated from the data).
  OokDecoder();
  /// Validates the configuration; throws ConfigError naming the field.
  explicit OokDecoder(const Config& config);

  /// One event (polarity > 0 is ON, otherwise OFF). Times should not decrease; an earlier
  /// timestamp is taken as equal to the previous one.
  void on_event(TimeUs t, int polarity);
  /// A batch of region-pooled events.
  void accept(std::span<const PolarityEvent> events);
  /// A batch of CD events already restricted to the LED region (p = 1 ON, 0 OFF).
  void accept(EventSpan events);
  /// Time has advanced to `now` without further events: decode what is complete.
  void flush(TimeUs now);
  /// End of stream: decodes the pending character if its frame has been seen completely.
  void finish();
  /// Clears all state (keeps the configuration).
  void reset();

  /// Characters decoded so far (accumulated until take_chars()).
  [[nodiscard]] const std::vector<DecodedChar>& chars() const noexcept { return chars_; }
  /// Moves the decoded characters out (drain).
  [[nodiscard]] std::vector<DecodedChar> take_chars();
  /// Payloads of chars() as a string.
  [[nodiscard]] std::string text() const;
  [[nodiscard]] Stats stats() const noexcept;
  [[nodiscard]] const Config& config() const noexcept { return config_; }
  /// Current bit-rate estimate (bit/s); 0 while it is being estimated.
  [[nodiscard]] double bit_rate_hz() const noexcept { return period_us_ > 0.0 ? 1e6 / period_us_ : 0.0; }
  /// Current L (each event adds +/- c) and Schmitt state (+1, -1, 0 = unknown).
  [[nodiscard]] double level() const noexcept { return level_; }
  [[nodiscard]] int state() const noexcept { return state_; }
  /// The learnt edge delays (µs): index [0 = rising, 1 = falling][run before the edge - 1, last = 4+].
  [[nodiscard]] const std::array<std::array<double, 4>, 2>& edge_delays_us() const noexcept { return delay_; }

  /// Calls `cb` for every trace sample (every `trace_every`-th event); empty function = off.
  void set_trace_callback(TraceCallback cb) { trace_cb_ = std::move(cb); }
  /// The last `trace_capacity` samples, oldest first.
  [[nodiscard]] std::vector<SignalSample> trace() const;

 private:
  using Edge = detail::OokEdge;
  enum class Mode : std::uint8_t { kSearch, kInMessage, kWaitStart };

  static constexpr std::size_t kDecayTable = 256;  // exp(-alpha dt) tabulated for dt < 256 µs
  static constexpr std::size_t kBinsPerBit = 8;
  static constexpr std::size_t kBinCount = 512;  // 64 bits of event counts
  static constexpr int kFeatures = 4;            // ON/OFF counts in each half of a bit
  static constexpr int kContexts = 32;           // the bit, the three before it and the next

  struct Frame;  // one character decision (defined in the .cpp)
  struct ContextStats {
    std::array<double, kFeatures> mean{};
    std::array<double, kFeatures> dev{};
    std::uint64_t n = 0;
  };

  [[nodiscard]] static const Config& validated(const Config& config);
  void process_event(TimeUs t, int sigma);
  void decay_crossing(TimeUs t_from, double from, double to, double from_on);
  [[nodiscard]] bool rise_backed(double level_on) const noexcept;
  void learn_hold(TimeUs t_rise, TimeUs t_fall) noexcept;
  void schmitt_flip(TimeUs t, int flip);
  /// Half-width of the centred hysteresis band between an on level and an off level of L:
  /// kappa of half their distance, floored at min_threshold.
  [[nodiscard]] double half_band(double level_on, double level_off) const noexcept;
  void provisional_off_threshold() noexcept;
  void start_rate(double period_us, TimeUs t0);
  void estimator_event(TimeUs t, int sigma);
  void finish_estimation(bool final);
  void on_edge(const Edge& e);
  void run_deadlines(TimeUs now);
  void decode_current_char();
  void collect_edges(double phase, Frame& f) const;
  void sample_bits(double phase, Frame& f) const;
  void correct_parity(Frame& f) const;
  [[nodiscard]] double evaluate(double phase, Frame& f) const;
  void bit_features(Frame& f) const;
  void learn(const Frame& f);
  void start_message_at(const Edge& e, double high_bits, bool new_message);
  [[nodiscard]] unsigned context_of(const Frame& f, int k) const noexcept;
  [[nodiscard]] int match_edge(const Frame& f, double t_boundary, int dir) const noexcept;
  [[nodiscard]] int run_class(double run_bits) const noexcept;
  [[nodiscard]] int state_at(double t) const noexcept;
  [[nodiscard]] bool falling_between(double a, double b) const noexcept;
  [[nodiscard]] double count_between(double a, double b, bool on) const noexcept;

  Config config_;
  FrameLayout layout_;
  int frame_bits_ = 11;

  // bit clock
  double period_us_ = 0.0;  // current bit period estimate (0 = unknown)
  double nominal_period_us_ = 0.0;
  bool rate_estimated_ = false;
  double alpha_per_us_ = 0.0;
  std::array<double, kDecayTable> decay_{};  // exp(-alpha dt), dt = 0 .. kDecayTable - 1 µs

  // leaky integrator + Schmitt trigger
  double level_ = 0.0;
  double level_on_ = 0.0;  // L_on: leaky integral of the ON events alone (same alpha and c as L)
  TimeUs t_last_ = 0;
  bool have_event_ = false;
  TimeUs t_first_ = 0;
  int state_ = 0;
  double run_extreme_ = 0.0;
  double peak_on_ = 0.0;
  double peak_off_ = 0.0;
  std::uint64_t n_peak_on_ = 0;
  std::uint64_t n_peak_off_ = 0;
  double theta_on_ = 0.0;
  double theta_off_ = 0.0;
  double hold_on_ = 0.0;         // EMA of the level long on runs hold (learn_hold; centred mode)
  std::uint64_t n_hold_on_ = 0;
  bool restart_ = false;  // thresholds were re-learnt: the next falling edge may start a message
  bool skip_run_ = false;    // centred: do not learn the extrema from the run in progress
  bool unverified_ = false;  // the current message started on a guessed edge (mid-stream join)
  int verified_ = 0;         // clean frames in a row since then
  int hunts_ = 0;            // re-framings since the last clean frame
  int bad_run_ = 0;          // failed frames in a row while locked
  static constexpr int kFramesToVerify = 2;
  static constexpr int kMaxHunts = 64;

  // event counts in bins of T/kBinsPerBit (for the count statistics)
  std::array<std::array<std::uint16_t, 2>, kBinCount> bins_{};
  std::array<float, kBinCount> bin_lo_{};  // lowest L in each bin (continuous L(t), for learn_hold)
  double bin_origin_us_ = 0.0;
  double bin_width_us_ = 1.0;
  double bins_per_us_ = 1.0;
  std::int64_t bin_head_ = -1;

  // framer
  CircularBuffer<Edge> edges_;
  Mode mode_ = Mode::kSearch;
  double phase_us_ = 0.0;        // start of the current character (gauge: delay-corrected edges)
  double last_phase_us_ = -1.0;  // refined phase of the previous contiguous character (< 0: none)
  bool acquire_ = true;          // current character starts a message: search the phase widely
  TimeUs deadline_ = 0;          // decode the current character once time passes this
  bool next_first_ = false;
  int lead_run_ = 3;             // run class of the high run before the current start edge
  unsigned history_ = 0xF;       // last decided bits, newest in bit 0
  std::array<std::array<double, 4>, 2> delay_{};
  std::array<std::array<std::uint64_t, 4>, 2> delay_n_{};
  std::array<ContextStats, kContexts> context_{};
  double count_scale_ = 0.0;     // EMA of the events per bit (all bits)

  // rate estimator (bit_rate_hz == 0)
  bool estimating_ = false;
  CircularBuffer<PolarityEvent> est_events_;
  std::vector<TimeUs> est_edges_;
  double est_level_ = 0.0;
  int est_state_ = 0;

  // outputs
  std::vector<DecodedChar> chars_;
  Stats stats_;
  CircularBuffer<SignalSample> trace_;
  std::size_t trace_count_ = 0;
  TraceCallback trace_cb_;
};

}  // namespace evlink::estimator
