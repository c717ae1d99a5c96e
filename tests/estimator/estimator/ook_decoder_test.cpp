// OokDecoder: configuration checks, the Schmitt trigger, seeded synthetic blinking streams at
// 1, 5 and 10 kHz (exact text, bit-rate estimation, glitches, gaps, message boundaries, both frame
// formats, streaming invariance, a bright LED's slow OFF tails and ON bursts) and the two real
// recordings of Wang et al. (IROS 2022).
#include "evlink/estimator/ook_decoder.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/estimator/framing.hpp"
#include "evlink/estimator/text_metrics.hpp"
#include "testing/shared_data.hpp"

namespace evlink::estimator {
namespace {

// ------------------------------------------------------------------------------------------
// Synthetic blinking LED, pooled over its region: at every transition of the line a burst of
// Poisson(events_per_edge) events of the transition's polarity (ON for rising), delayed by a
// jittered latency and spread exponentially; uniform background events of random polarity;
// Gaussian jitter of the transmitter's edges; optional clock error and short glitch bursts.

struct BlinkSpec {
  std::uint64_t seed = 1;
  double bit_rate_hz = 1000.0;
  double events_per_edge = 40.0;     ///< mean burst size (geometric mean of ON and OFF)
  double on_off_ratio = 1.15;        ///< ON burst / OFF burst size
  double burst_tau_bits = 0.08;      ///< exponential spread of a burst (bits)
  double latency_bits = 0.05;        ///< mean delay of a burst after its edge (bits)
  double latency_jitter_bits = 0.02; ///< (bits, standard deviation)
  double edge_jitter_bits = 0.01;    ///< transmitter edge jitter (bits, standard deviation)
  double noise_rate_hz = 2000.0;     ///< background events per second
  double clock_ppm = 0.0;            ///< transmitter clock error
  double glitch_rate_hz = 0.0;       ///< short same-polarity bursts per second
  int glitch_events = 3;             ///< events per glitch burst
};

std::vector<PolarityEvent> blink_events(const std::vector<std::uint8_t>& bits, const BlinkSpec& s,
                                        TimeUs t0 = 1000) {
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::bernoulli_distribution coin(0.5);
  const double T = 1e6 / s.bit_rate_hz * (1.0 + s.clock_ppm * 1e-6);
  std::vector<PolarityEvent> out;
  auto emit = [&](double t, int p) {
    out.push_back(PolarityEvent{static_cast<TimeUs>(std::floor(t)), static_cast<std::int8_t>(p)});
  };
  std::exponential_distribution<double> spread(1.0 / (s.burst_tau_bits * T));
  int prev = 1;
  for (std::size_t k = 0; k < bits.size(); ++k) {
    const int b = bits[k] != 0 ? 1 : 0;
    if (b == prev) continue;
    prev = b;
    const double edge = static_cast<double>(t0) + static_cast<double>(k) * T + s.edge_jitter_bits * T * gauss(rng);
    const double size = s.events_per_edge * (b != 0 ? std::sqrt(s.on_off_ratio) : 1.0 / std::sqrt(s.on_off_ratio));
    const int n = std::poisson_distribution<int>(size)(rng);
    const double latency = std::max(0.0, s.latency_bits + s.latency_jitter_bits * gauss(rng)) * T;
    for (int i = 0; i < n; ++i) emit(edge + latency + spread(rng), b != 0 ? 1 : -1);
  }
  const double t_end = static_cast<double>(t0) + static_cast<double>(bits.size()) * T;
  if (s.noise_rate_hz > 0.0) {
    std::exponential_distribution<double> gap(s.noise_rate_hz * 1e-6);
    for (double t = static_cast<double>(t0) + gap(rng); t < t_end; t += gap(rng)) emit(t, coin(rng) ? 1 : -1);
  }
  if (s.glitch_rate_hz > 0.0) {
    std::exponential_distribution<double> gap(s.glitch_rate_hz * 1e-6);
    for (double t = static_cast<double>(t0) + gap(rng); t < t_end; t += gap(rng)) {
      const int p = coin(rng) ? 1 : -1;
      for (int i = 0; i < s.glitch_events; ++i) emit(t + 0.01 * T * i, p);
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const PolarityEvent& a, const PolarityEvent& b) { return a.t < b.t; });
  return out;
}

/// `repeats` copies of `text`, each an idle-framed message.
std::vector<std::uint8_t> message_bits(std::string_view text, int repeats,
                                       FrameFormat f = FrameFormat::kUart7E2MsbFirst) {
  std::vector<std::uint8_t> bits;
  for (int i = 0; i < repeats; ++i) {
    const auto m = encode_message(text, f, 20, 40);
    bits.insert(bits.end(), m.begin(), m.end());
  }
  return bits;
}

std::string repeat(std::string_view s, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += s;
  return out;
}

constexpr std::string_view kText =
    "Hello, evlink! The quick brown fox jumps over the lazy dog 0123456789.\n"
    "Line two: ~!@#$%^&*()_+{}|:\"<>?[];',./`";

OokDecoder::Config config_at(double bit_rate_hz) {
  OokDecoder::Config c;
  c.bit_rate_hz = bit_rate_hz;
  return c;
}

std::string decode_all(const OokDecoder::Config& cfg, const std::vector<PolarityEvent>& events) {
  OokDecoder d(cfg);
  d.accept(events);
  d.finish();
  return d.text();
}

// ------------------------------------------------------------------------------------------
// Text accuracy: Levenshtein alignment of decoded against sent.

struct Accuracy {
  std::size_t distance = 0;  ///< edit distance (characters)
  double chars = 0.0;        ///< 1 - CER = 1 - distance / sent length
  double bits = 0.0;         ///< payload bits equal in aligned characters; indels count 7 bits wrong
};

Accuracy accuracy(std::string_view got, std::string_view want) {
  const std::size_t n = got.size();
  const std::size_t m = want.size();
  std::vector<std::size_t> d((n + 1) * (m + 1));
  auto at = [&](std::size_t i, std::size_t j) -> std::size_t& { return d[i * (m + 1) + j]; };
  for (std::size_t i = 0; i <= n; ++i) at(i, 0) = i;
  for (std::size_t j = 0; j <= m; ++j) at(0, j) = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      at(i, j) = std::min({at(i - 1, j) + 1, at(i, j - 1) + 1, at(i - 1, j - 1) + (got[i - 1] != want[j - 1] ? 1U : 0U)});
    }
  }
  Accuracy a;
  a.distance = at(n, m);
  a.chars = m == 0 ? 1.0 : 1.0 - static_cast<double>(a.distance) / static_cast<double>(m);
  std::size_t bad_bits = 0;
  std::size_t i = n;
  std::size_t j = m;
  while (i > 0 || j > 0) {
    if (i > 0 && j > 0 && at(i, j) == at(i - 1, j - 1) + (got[i - 1] != want[j - 1] ? 1U : 0U)) {
      const unsigned x = static_cast<unsigned char>(got[i - 1]) ^ static_cast<unsigned char>(want[j - 1]);
      for (int b = 0; b < 7; ++b) bad_bits += (x >> b) & 1U;
      --i;
      --j;
    } else if (i > 0 && at(i, j) == at(i - 1, j) + 1) {
      bad_bits += 7;
      --i;
    } else {
      bad_bits += 7;
      --j;
    }
  }
  a.bits = m == 0 ? 1.0 : 1.0 - static_cast<double>(bad_bits) / (7.0 * static_cast<double>(m));
  return a;
}

/// The decoded characters split at message starts.
std::vector<std::string> messages_of(const std::vector<DecodedChar>& chars) {
  std::vector<std::string> out;
  for (const auto& c : chars) {
    if (c.first_in_message || out.empty()) out.emplace_back();
    out.back().push_back(c.value);
  }
  return out;
}

// ------------------------------------------------------------------------------------------
// Configuration

TEST(OokDecoderConfig, DefaultsAreValid) {
  EXPECT_NO_THROW(OokDecoder{});
  const OokDecoder d;
  EXPECT_EQ(d.bit_rate_hz(), 0.0);  // estimated from the data
  EXPECT_EQ(d.config().framing, FrameFormat::kUart7E2MsbFirst);
  EXPECT_DOUBLE_EQ(d.config().contrast, 0.1);
  EXPECT_DOUBLE_EQ(d.config().corner_fraction, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(d.config().idle_bits_for_start, 12.0);
  EXPECT_DOUBLE_EQ(d.config().idle_bits_for_end, 30.0);
  EXPECT_DOUBLE_EQ(OokDecoder(config_at(504.0)).bit_rate_hz(), 504.0);
}

TEST(OokDecoderConfig, InvalidValuesNameTheField) {
  using Config = OokDecoder::Config;
  struct Case {
    const char* field;
    void (*apply)(Config&);
  };
  const Case cases[] = {
      {"bit_rate_hz", [](Config& c) { c.bit_rate_hz = -1.0; }},
      {"bit_rate_hz", [](Config& c) { c.bit_rate_hz = 2e6; }},
      {"bit_rate_hz", [](Config& c) { c.bit_rate_hz = std::nan(""); }},
      {"contrast", [](Config& c) { c.contrast = 0.0; }},
      {"corner_fraction", [](Config& c) { c.corner_fraction = -0.5; }},
      {"kappa", [](Config& c) { c.kappa = 1.0; }},
      {"peak_ema_beta", [](Config& c) { c.peak_ema_beta = 0.0; }},
      {"min_threshold", [](Config& c) { c.min_threshold = -1.0; }},
      {"initial_threshold", [](Config& c) { c.initial_threshold = 0.0; }},
      {"theta_on", [](Config& c) { c.theta_on = -1.0; }},
      {"theta_off", [](Config& c) { c.theta_off = 0.5; }},
      {"idle_bits_for_start", [](Config& c) { c.idle_bits_for_start = 10.0; }},
      {"idle_bits_for_end", [](Config& c) { c.idle_bits_for_end = 11.0; }},
      {"latency_beta", [](Config& c) { c.latency_beta = 1.5; }},
      {"phase_gain", [](Config& c) { c.phase_gain = 0.0; }},
      {"period_gain", [](Config& c) { c.period_gain = -0.1; }},
      {"anomaly_weight", [](Config& c) { c.anomaly_weight = -1.0; }},
      {"context_beta", [](Config& c) { c.context_beta = 0.0; }},
      {"phase_search_bits", [](Config& c) { c.phase_search_bits = 0.5; }},
      {"resync_bits", [](Config& c) { c.resync_bits = 3.0; }},
      {"estimation_edges", [](Config& c) { c.estimation_edges = 4; }},
      {"estimation_buffer", [](Config& c) { c.estimation_buffer = 10; }},
      {"min_bit_rate_hz", [](Config& c) { c.min_bit_rate_hz = 0.0; }},
      {"max_bit_rate_hz", [](Config& c) { c.max_bit_rate_hz = 30.0; }},
      {"trace_every", [](Config& c) { c.trace_every = 0; }},
      {"edge_capacity", [](Config& c) { c.edge_capacity = 8; }},
      {"framing", [](Config& c) { c.framing = static_cast<FrameFormat>(7); }},
  };
  for (const auto& k : cases) {
    Config c;
    k.apply(c);
    try {
      OokDecoder d(c);
      ADD_FAILURE() << k.field << ": accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), k.field);
      EXPECT_EQ(std::string(e.what()).rfind(std::string(k.field) + ": ", 0), 0U) << e.what();
    }
  }
}

TEST(OokDecoderConfig, IdleStartMustExceedTheLongestRunOfTheFormat) {
  OokDecoder::Config c;
  c.framing = FrameFormat::kUart8N1LsbFirst;
  c.idle_bits_for_start = 9.5;  // 8N1: at most 9 high bits inside a character
  EXPECT_NO_THROW(OokDecoder{c});
  c.framing = FrameFormat::kUart7E2MsbFirst;  // 7E2: up to 10
  EXPECT_THROW(OokDecoder{c}, ConfigError);
}

// ------------------------------------------------------------------------------------------
// Leaky integrator and Schmitt trigger (fixed thresholds, hand-made events)

OokDecoder::Config fixed_thresholds() {
  OokDecoder::Config c = config_at(1000.0);
  c.adaptive_thresholds = false;
  c.theta_on = 1.0;
  c.theta_off = -1.0;
  return c;
}

void burst(OokDecoder& d, TimeUs t, int n, int polarity) {
  for (int i = 0; i < n; ++i) d.on_event(t + i, polarity);
}

TEST(OokDecoderSchmitt, LevelFollowsEquationOne) {
  OokDecoder d(fixed_thresholds());
  d.on_event(0, 1);
  EXPECT_DOUBLE_EQ(d.level(), 0.1);  // L_1 = c sigma_1
  d.on_event(100, -1);
  const double alpha = 2.0 * 3.14159265358979323846 * 1000.0 / 3.0 * 1e-6;  // rad/µs
  EXPECT_NEAR(d.level(), 0.1 * std::exp(-alpha * 100.0) - 0.1, 1e-12);
  d.on_event(100, -1);  // same timestamp: no decay
  EXPECT_NEAR(d.level(), 0.1 * std::exp(-alpha * 100.0) - 0.2, 1e-12);
}

TEST(OokDecoderSchmitt, HysteresisIgnoresGlitches) {
  OokDecoder d(fixed_thresholds());
  burst(d, 1000, 30, 1);  // LED switches on: L ~ +3
  EXPECT_EQ(d.state(), 1);
  EXPECT_EQ(d.stats().edges, 1U);
  // Short opposite-polarity glitches never reach theta_off while the state holds.
  for (TimeUs t = 3000; t < 20000; t += 700) burst(d, t, 6, -1);
  EXPECT_EQ(d.state(), 1);
  EXPECT_EQ(d.stats().edges, 1U);
  // Same-polarity glitches re-inforce nothing either.
  for (TimeUs t = 20300; t < 30000; t += 900) burst(d, t, 5, 1);
  EXPECT_EQ(d.stats().edges, 1U);
  // A real falling transition does.
  burst(d, 40000, 30, -1);
  EXPECT_EQ(d.state(), -1);
  EXPECT_EQ(d.stats().edges, 2U);
  // Between the thresholds the state holds in both directions.
  burst(d, 45000, 8, 1);
  EXPECT_EQ(d.state(), -1);
}

// Property: glitches of fewer than |theta| / c events never flip the state as long as they are
// apart enough for L to decay between them (1.5 ms = 3.1 time constants at 1 kbit/s: the
// geometric sum of the residuals stays below |theta|).
TEST(OokDecoderSchmitt, GlitchPropertyRandomised) {
  std::mt19937_64 rng(99);
  std::uniform_int_distribution<int> small(1, 8);  // 0.8 / (1 - e^-3.1) < |theta| = 1
  std::uniform_int_distribution<int> gap(1500, 4000);
  for (int trial = 0; trial < 1000; ++trial) {
    OokDecoder d(fixed_thresholds());
    burst(d, 0, 25, trial % 2 == 0 ? 1 : -1);
    const int state = d.state();
    TimeUs t = 2000;
    for (int g = 0; g < 6; ++g) {
      t += gap(rng);
      burst(d, t, small(rng), -state);
      t += 10;
    }
    ASSERT_EQ(d.state(), state) << "trial " << trial;
    ASSERT_EQ(d.stats().edges, 1U) << "trial " << trial;
  }
}

TEST(OokDecoderSchmitt, AdaptiveThresholdsFollowThePeaks) {
  // kappa * EMA of run extrema: stronger bursts raise the thresholds.
  BlinkSpec weak;
  weak.events_per_edge = 30;
  BlinkSpec strong = weak;
  strong.events_per_edge = 120;
  const auto bits = message_bits("thresholds", 1);
  OokDecoder a(config_at(1000.0));
  a.accept(blink_events(bits, weak));
  OokDecoder b(config_at(1000.0));
  b.accept(blink_events(bits, strong));
  EXPECT_GT(b.stats().theta_on, 2.5 * a.stats().theta_on);
  EXPECT_LT(b.stats().theta_off, 2.5 * a.stats().theta_off);
  EXPECT_GT(a.stats().theta_on, 0.0);
  EXPECT_LT(a.stats().theta_off, 0.0);
}

// ------------------------------------------------------------------------------------------
// Synthetic streams at 1, 5 and 10 kHz

class OokDecoderSynthetic : public ::testing::TestWithParam<double> {};

TEST_P(OokDecoderSynthetic, DecodesTextExactly) {
  const double f = GetParam();
  const auto bits = message_bits(kText, 3);
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    BlinkSpec s;
    s.seed = seed;
    s.bit_rate_hz = f;
    OokDecoder d(config_at(f));
    d.accept(blink_events(bits, s));
    d.finish();
    ASSERT_EQ(d.text(), repeat(kText, 3)) << "f=" << f << " seed=" << seed;
    const auto st = d.stats();
    EXPECT_EQ(st.messages, 3U);
    EXPECT_EQ(st.chars, 3 * kText.size());
    EXPECT_EQ(st.bits, 11 * st.chars);
    EXPECT_EQ(st.stop_errors, 0U);
    EXPECT_EQ(st.start_errors, 0U);
    for (const auto& c : d.chars()) ASSERT_TRUE(c.ok());
    // The first character of every message is flagged, and time-stamped at its start bit.
    const auto msgs = messages_of(d.chars());
    ASSERT_EQ(msgs.size(), 3U);
    const double T = 1e6 / f;
    const TimeUs first_start = 1000 + static_cast<TimeUs>(20 * T);
    EXPECT_NEAR(static_cast<double>(d.chars().front().t_start), static_cast<double>(first_start), 0.25 * T);
  }
}

TEST_P(OokDecoderSynthetic, EstimatesTheBitRateWithinOnePercent) {
  const double f = GetParam();
  const auto bits = message_bits(kText, 2);
  for (std::uint64_t seed = 11; seed <= 15; ++seed) {
    BlinkSpec s;
    s.seed = seed;
    s.bit_rate_hz = f;
    s.clock_ppm = (seed % 2 == 0 ? 1 : -1) * 2000.0;  // transmitter 0.2 % off nominal
    OokDecoder d;  // bit_rate_hz = 0: estimate
    d.accept(blink_events(bits, s));
    d.finish();
    const double truth = f / (1.0 + s.clock_ppm * 1e-6);
    EXPECT_TRUE(d.stats().bit_rate_estimated);
    EXPECT_NEAR(d.bit_rate_hz() / truth, 1.0, 0.01) << "f=" << f << " seed=" << seed;
    EXPECT_EQ(d.text(), repeat(kText, 2)) << "f=" << f << " seed=" << seed;
  }
}

TEST_P(OokDecoderSynthetic, SurvivesGlitchBurstsAndNoise) {
  const double f = GetParam();
  const auto bits = message_bits(kText, 2);
  for (std::uint64_t seed = 21; seed <= 23; ++seed) {
    BlinkSpec s;
    s.seed = seed;
    s.bit_rate_hz = f;
    s.glitch_rate_hz = f / 20.0;  // a 3-event glitch every 20 bits on average
    s.noise_rate_hz = 0.5 * f;
    s.edge_jitter_bits = 0.03;
    EXPECT_EQ(decode_all(config_at(f), blink_events(bits, s)), repeat(kText, 2)) << "f=" << f << " seed=" << seed;
  }
}

TEST_P(OokDecoderSynthetic, IdleGapsBetweenCharactersKeepTheMessage) {
  // UART allows any idle time after the stop bits; as long as the high run before the next
  // start bit stays within idle_bits_for_start it is still the same message.
  const double f = GetParam();
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> gap(0, 9);
  std::vector<std::uint8_t> bits(20, 1);
  for (const char ch : kText) {
    int n = 0;
    const auto frame = encode_char(static_cast<std::uint8_t>(ch), FrameFormat::kUart7E2MsbFirst, &n);
    bits.insert(bits.end(), frame.begin(), frame.begin() + n);
    int run = 0;
    while (run < n && frame[static_cast<std::size_t>(n - 1 - run)] != 0) ++run;
    bits.insert(bits.end(), static_cast<std::size_t>(std::min(gap(rng), 11 - run)), 1);
  }
  bits.insert(bits.end(), 40, 1);
  BlinkSpec s;
  s.bit_rate_hz = f;
  OokDecoder d(config_at(f));
  d.accept(blink_events(bits, s));
  d.finish();
  EXPECT_EQ(d.text(), kText);
  EXPECT_EQ(d.stats().messages, 1U);
}

TEST_P(OokDecoderSynthetic, UartEightNOneFraming) {
  const double f = GetParam();
  std::string text(kText);
  text += "\x80\xA9\xFF\x01";  // 8N1 carries full bytes
  const auto bits = message_bits(text, 2, FrameFormat::kUart8N1LsbFirst);
  BlinkSpec s;
  s.bit_rate_hz = f;
  s.seed = 3;
  OokDecoder::Config c = config_at(f);
  c.framing = FrameFormat::kUart8N1LsbFirst;
  OokDecoder d(c);
  d.accept(blink_events(bits, s));
  d.finish();
  EXPECT_EQ(d.text(), repeat(text, 2));
  for (const auto& ch : d.chars()) {
    EXPECT_EQ(ch.bit_count, 10);
    EXPECT_TRUE(ch.parity_ok);  // no parity bit: always true
  }
}

INSTANTIATE_TEST_SUITE_P(OokBitRates, OokDecoderSynthetic, ::testing::Values(1000.0, 5000.0, 10000.0),
                         [](const ::testing::TestParamInfo<double>& i) {
                           return std::to_string(static_cast<int>(i.param)) + "Hz";
                         });

// ------------------------------------------------------------------------------------------
// Streaming behaviour

TEST(OokDecoderStreaming, ChunkingAndFlushDoNotChangeTheResult) {
  BlinkSpec s;
  s.bit_rate_hz = 5000;
  const auto events = blink_events(message_bits(kText, 2), s);
  OokDecoder whole(config_at(5000));
  whole.accept(events);
  whole.finish();
  std::mt19937_64 rng(17);
  for (int trial = 0; trial < 20; ++trial) {
    OokDecoder::Config c = config_at(trial % 2 == 0 ? 5000.0 : 0.0);  // also while estimating
    OokDecoder d(c);
    std::uniform_int_distribution<std::size_t> len(1, 5000);
    for (std::size_t i = 0; i < events.size();) {
      const std::size_t n = std::min(len(rng), events.size() - i);
      if (n % 3 == 0) {
        for (std::size_t k = 0; k < n; ++k) d.on_event(events[i + k].t, events[i + k].polarity);
      } else {
        d.accept(std::span<const PolarityEvent>(events).subspan(i, n));
      }
      i += n;
      d.flush(events[i - 1].t);
    }
    d.finish();
    ASSERT_EQ(d.chars().size(), whole.chars().size()) << "trial " << trial;
    if (trial % 2 == 0) {
      for (std::size_t k = 0; k < d.chars().size(); ++k) {
        ASSERT_EQ(d.chars()[k].value, whole.chars()[k].value);
        ASSERT_EQ(d.chars()[k].t_start, whole.chars()[k].t_start);
        ASSERT_EQ(d.chars()[k].bits, whole.chars()[k].bits);
      }
    } else {
      ASSERT_EQ(d.text(), whole.text()) << "trial " << trial;
    }
  }
}

TEST(OokDecoderStreaming, EventSpanOverloadMatchesPolarityEvents) {
  BlinkSpec s;
  s.bit_rate_hz = 1000;
  const auto events = blink_events(message_bits("span", 1), s);
  std::vector<Event> cd;
  cd.reserve(events.size());
  for (const auto& e : events) cd.push_back(make_event(e.t, 10, 20, e.polarity > 0 ? 1 : 0));
  OokDecoder a(config_at(1000));
  a.accept(events);
  a.finish();
  OokDecoder b(config_at(1000));
  b.accept(EventSpan(cd));
  b.finish();
  EXPECT_EQ(a.text(), "span");
  EXPECT_EQ(b.text(), a.text());
  EXPECT_EQ(b.stats().events, a.stats().events);
  EXPECT_EQ(b.stats().edges, a.stats().edges);
}

TEST(OokDecoderStreaming, CharactersArriveWithBoundedLatency) {
  // Each character is out once the stream has passed its frame end by 3 bits (the decision
  // waits for the next start bit), without finish().
  BlinkSpec s;
  s.bit_rate_hz = 1000;
  const double T = 1000.0;
  const auto events = blink_events(message_bits(kText, 1), s);
  OokDecoder d(config_at(1000));
  for (const auto& e : events) {
    d.on_event(e.t, e.polarity);
    // Frames of the message start at 1000 µs + (20 + 11 i) T.
    const double due = (static_cast<double>(e.t) - 1000.0 - 3.0 * T) / T - 20.0;  // bits past frame ends
    const auto complete = static_cast<std::size_t>(std::clamp(std::floor(due / 11.0), 0.0, 1e9));
    ASSERT_GE(d.chars().size(), std::min(complete, kText.size())) << "t=" << e.t;
  }
  d.flush(events.back().t + 100000);
  EXPECT_EQ(d.text(), kText);
}

TEST(OokDecoderStreaming, DrainTraceAndEmptyStreams) {
  OokDecoder::Config c = config_at(1000);
  c.trace_capacity = 64;
  c.trace_every = 2;
  OokDecoder d(c);
  d.finish();  // no events: nothing happens
  d.flush(1000000);
  EXPECT_TRUE(d.chars().empty());
  std::size_t calls = 0;
  d.set_trace_callback([&](const SignalSample&) { ++calls; });
  BlinkSpec s;
  const auto events = blink_events(message_bits("trace", 1), s);
  d.accept(events);
  d.finish();
  EXPECT_EQ(calls, (events.size() + 1) / 2);
  const auto tr = d.trace();
  ASSERT_EQ(tr.size(), 64U);
  for (std::size_t i = 1; i < tr.size(); ++i) EXPECT_LE(tr[i - 1].t, tr[i].t);
  for (const auto& x : tr) {
    EXPECT_TRUE(x.state == 1 || x.state == -1);
    EXPECT_GT(x.theta_on, 0.0F);
    EXPECT_LT(x.theta_off, 0.0F);
  }
  const auto drained = d.take_chars();
  EXPECT_EQ(drained.size(), 5U);
  EXPECT_TRUE(d.chars().empty());
  d.reset();
  EXPECT_EQ(d.stats().events, 0U);
  EXPECT_TRUE(d.trace().empty());
}

TEST(OokDecoderStreaming, ShortStreamEstimatesAtFinish) {
  // Fewer edges than Config::estimation_edges: the rate is estimated (and the buffer replayed)
  // at finish().
  BlinkSpec s;
  s.bit_rate_hz = 2000;
  OokDecoder d;
  d.accept(blink_events(message_bits("abc", 1), s));
  EXPECT_EQ(d.bit_rate_hz(), 0.0);
  d.finish();
  EXPECT_NEAR(d.bit_rate_hz(), 2000.0, 20.0);
  EXPECT_EQ(d.text(), "abc");
}

TEST(OokDecoderStreaming, MessagesAreSeparatedByIdleLine) {
  BlinkSpec s;
  s.bit_rate_hz = 5000;
  std::vector<std::uint8_t> bits;
  for (const char* m : {"first", "second", "third"}) {
    const auto b = encode_message(m, FrameFormat::kUart7E2MsbFirst, 15, 35);
    bits.insert(bits.end(), b.begin(), b.end());
  }
  OokDecoder d(config_at(5000));
  d.accept(blink_events(bits, s));
  d.finish();
  const auto msgs = messages_of(d.chars());
  ASSERT_EQ(msgs.size(), 3U);
  EXPECT_EQ(msgs[0], "first");
  EXPECT_EQ(msgs[1], "second");
  EXPECT_EQ(msgs[2], "third");
  EXPECT_EQ(d.stats().messages, 3U);
}

// ------------------------------------------------------------------------------------------
// Real recordings (Wang et al., IROS 2022; region-pooled "t_us,p" files)

std::vector<PolarityEvent> load_pooled_csv(const std::filesystem::path& path) {
  const std::string text = evlink::testing::read_file(path);
  std::vector<PolarityEvent> out;
  out.reserve(text.size() / 10);
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    if (line.empty() || line[0] == '#' || line[0] == 't') continue;
    const std::size_t comma = line.find(',');
    if (comma == std::string_view::npos) continue;
    TimeUs t = 0;
    int p = 0;
    std::from_chars(line.data(), line.data() + comma, t);
    std::from_chars(line.data() + comma + 1, line.data() + line.size(), p);
    out.push_back(PolarityEvent{t, static_cast<std::int8_t>(p > 0 ? 1 : -1)});
  }
  return out;
}

std::string load_message() {
  const auto p = evlink::testing::shared_file("wang2022/message.txt");
  return p ? evlink::testing::read_file(*p) : std::string();
}

struct RealResult {
  Accuracy acc;
  std::size_t decoded = 0;
  double bit_rate_hz = 0.0;
};

// Decodes a recording with the default configuration (only the bit rate set, or estimated) and
// scores the decoded message that best matches the sent text. Both recordings end with one
// extra low bit after the last character, which frames as DEL (0x7F); it is not part of the text.
RealResult decode_recording(const std::vector<PolarityEvent>& events, double bit_rate_hz, const std::string& sent) {
  OokDecoder d(config_at(bit_rate_hz));
  d.accept(events);
  d.finish();
  RealResult r;
  r.bit_rate_hz = d.bit_rate_hz();
  r.acc.chars = -1.0;
  for (std::string m : messages_of(d.chars())) {
    while (!m.empty() && m.back() == '\x7F') m.pop_back();
    const Accuracy a = accuracy(m, sent);
    if (a.chars > r.acc.chars) {
      r.acc = a;
      r.decoded = m.size();
    }
  }
  return r;
}

TEST(OokDecoderRealData, Wang504Hz100mIsLossless) {
  EVLINK_REQUIRE_SHARED(path, "wang2022/504hz_100m.csv.gz");
  const std::string sent = load_message();
  ASSERT_EQ(sent.size(), 618U);
  const auto events = load_pooled_csv(path);
  ASSERT_EQ(events.size(), 1504474U);
  for (const double rate : {504.0, 0.0}) {
    const RealResult r = decode_recording(events, rate, sent);
    std::printf("[ wang2022 504hz_100m ] bit rate %s %.3f Hz: %zu chars decoded, char accuracy %.4f, bit accuracy %.5f\n",
                rate > 0 ? "given" : "estimated", r.bit_rate_hz, r.decoded, r.acc.chars, r.acc.bits);
    EXPECT_EQ(r.acc.distance, 0U) << "rate " << rate;
    EXPECT_EQ(r.decoded, 618U);
    EXPECT_NEAR(r.bit_rate_hz, 504.0, 5.04);
  }
}

TEST(OokDecoderRealData, Wang3125Hz30mAtLeast98Percent) {
  EVLINK_REQUIRE_SHARED(path, "wang2022/3125hz_30m.csv.gz");
  const std::string sent = load_message();
  ASSERT_EQ(sent.size(), 618U);
  const auto events = load_pooled_csv(path);
  ASSERT_EQ(events.size(), 1107543U);
  for (const double rate : {3125.0, 0.0}) {
    const RealResult r = decode_recording(events, rate, sent);
    std::printf("[ wang2022 3125hz_30m ] bit rate %s %.3f Hz: %zu chars decoded, char accuracy %.4f, bit accuracy %.5f "
                "(reference decoder: 0.877 / 0.986)\n",
                rate > 0 ? "given" : "estimated", r.bit_rate_hz, r.decoded, r.acc.chars, r.acc.bits);
    EXPECT_GE(r.acc.chars, 0.98) << "rate " << rate;
    EXPECT_GE(r.acc.bits, 0.995) << "rate " << rate;
    EXPECT_NEAR(r.bit_rate_hz, 3125.0, 31.25);
  }
}

// ---- ON-only signals (emulated EVK4: region events are mostly ON while the LED is lit) ----

// Region-pooled events of a line: ON events at on_rate_hz while high, OFF events at off_rate_hz
// all the time (the trail behind a moving LED), Poisson, seeded.
std::vector<PolarityEvent> on_only_stream(const std::vector<std::uint8_t>& bits, double bit_rate_hz,
                                          double on_rate_hz, double off_rate_hz, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const double t_end = static_cast<double>(bits.size()) * 1e6 / bit_rate_hz;
  std::vector<PolarityEvent> out;
  std::exponential_distribution<double> next_on(on_rate_hz * 1e-6);
  for (double t = next_on(rng); t < t_end; t += next_on(rng)) {
    if (bits[static_cast<std::size_t>(t * 1e-6 * bit_rate_hz)] != 0) out.push_back({static_cast<TimeUs>(t), 1});
  }
  std::exponential_distribution<double> next_off(off_rate_hz * 1e-6);
  for (double t = next_off(rng); t < t_end; t += next_off(rng)) out.push_back({static_cast<TimeUs>(t), -1});
  std::stable_sort(out.begin(), out.end(), [](const PolarityEvent& a, const PolarityEvent& b) { return a.t < b.t; });
  return out;
}

std::string decode_stream(std::span<const PolarityEvent> ev, double bit_rate_hz, bool centred) {
  OokDecoder::Config c;
  c.bit_rate_hz = bit_rate_hz;
  c.centred_thresholds = centred;
  OokDecoder d(c);
  d.accept(ev);
  d.finish();
  return d.text();
}

constexpr std::string_view kOnOnlyText = "The farthest known star ever observed from Earth";

TEST(OokDecoderOnOnly, CentredThresholdsDecodeWhatSymmetricOnesCannot) {
  // Symmetric thresholds (the paper's) need L < θ_off < 0 for a falling edge, which an ON-only
  // signal never reaches during a short 0 bit; centred ones sit between the two levels of L.
  for (const double f : {1000.0, 5000.0, 10000.0}) {
    const std::vector<std::uint8_t> bits = encode_message(kOnOnlyText, FrameFormat::kUart7E2MsbFirst, 16, 16);
    const std::vector<PolarityEvent> ev = on_only_stream(bits, f, 60.0 * f, 2.0 * f, 3);
    const std::string centred = decode_stream(ev, f, true);
    const std::string paper = decode_stream(ev, f, false);
    const TextScore sc = score_text(kOnOnlyText, centred);
    const TextScore sp = score_text(kOnOnlyText, paper);
    std::printf("[ measured ] ON-only %5.0f bit/s: centred char accuracy %.3f, symmetric %.3f\n", f,
                sc.character_accuracy, sp.character_accuracy);
    // (The first character may be lost: the thresholds are still being learnt on the idle line.)
    EXPECT_GE(sc.character_accuracy, 0.95) << "f " << f << ": '" << centred << "'";
    EXPECT_LT(sp.character_accuracy, 0.5) << "f " << f;
  }
}

TEST(OokDecoderOnOnly, TheFirstCharacterAfterALitIdleLineIsKept) {
  // GIVEN a lit idle line that keeps L far above the initial threshold (a moving LED: its leading
  // edge fires ON events all the time) and pixels that go on firing ON events for a while after
  // the light fell (emulated EVK4: a tail whose rate decays over ~0.3 bit), so that some arrive
  // after L has crossed the provisional off threshold at the first start bit
  for (const double f : {1000.0, 5000.0}) {
    const std::vector<std::uint8_t> bits = encode_message(kOnOnlyText, FrameFormat::kUart7E2MsbFirst, 20, 16);
    const double period_us = 1e6 / f;
    int kept = 0;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      std::mt19937_64 rng(seed);
      std::uniform_real_distribution<double> unit(0.0, 1.0);
      std::exponential_distribution<double> next_on(300.0 * f * 1e-6);
      const double t_end = static_cast<double>(bits.size()) * period_us;
      std::vector<PolarityEvent> ev;
      double lit_until = 0.0;  // end of the last high bit so far
      for (double t = next_on(rng); t < t_end; t += next_on(rng)) {
        const auto k = static_cast<std::size_t>(t / period_us);
        if (bits[k] != 0) lit_until = static_cast<double>(k + 1) * period_us;
        const double keep = bits[k] != 0 ? 1.0 : std::exp(-(t - lit_until) / (0.3 * period_us));
        if (unit(rng) < keep) ev.push_back({static_cast<TimeUs>(t), 1});
      }
      // WHEN the tracked pipeline's decoder (centred thresholds) decodes it
      const std::string text = decode_stream(ev, f, true);
      // THEN the first character is decoded too, not lost while the thresholds are learnt
      if (text.rfind("The ", 0) == 0) {
        ++kept;
      } else {
        std::printf("  %5.0f bit/s seed %llu: '%s'\n", f, static_cast<unsigned long long>(seed), text.c_str());
      }
    }
    std::printf("[ measured ] %5.0f bit/s: first character kept in %d/10 streams\n", f, kept);
    EXPECT_EQ(kept, 10) << "f " << f;
  }
}

TEST(OokDecoderOnOnly, JoinsAStreamMidMessageAndResynchronises) {
  // A receiver that starts inside a message must not stay locked on a data edge: frames that fail
  // their checks are dropped and re-framed until two in a row pass.
  const std::vector<std::uint8_t> one = encode_message(kOnOnlyText, FrameFormat::kUart7E2MsbFirst, 0, 0);
  std::vector<std::uint8_t> bits;
  for (int c = 0; c < 3; ++c) bits.insert(bits.end(), one.begin(), one.end());  // back to back
  bits.insert(bits.end(), 20, 1);
  const double f = 5000.0;
  const std::vector<PolarityEvent> all = on_only_stream(bits, f, 300'000, 10'000, 9);
  std::mt19937_64 rng(21);
  std::uniform_int_distribution<std::size_t> start_bit(1, one.size() - 1);
  int good = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const auto t0 = static_cast<TimeUs>(static_cast<double>(start_bit(rng)) * 1e6 / f);
    const auto from = std::lower_bound(all.begin(), all.end(), t0,
                                       [](const PolarityEvent& e, TimeUs t) { return e.t < t; });
    const std::string text = decode_stream(std::span<const PolarityEvent>(&*from, static_cast<std::size_t>(all.end() - from)), f, true);
    // The two later copies come through (a few bit errors at this signal-to-noise ratio), not
    // shifted by a frame locked on a data edge, which would garble every character.
    const std::string two = std::string(kOnOnlyText) + std::string(kOnOnlyText);
    const std::string tail = text.size() > two.size() ? text.substr(text.size() - two.size()) : text;
    if (score_text(two, tail).character_accuracy >= 0.85) {
      ++good;
    } else {
      std::printf("  join at %lld us: '%s'\n", static_cast<long long>(t0), text.c_str());
    }
  }
  std::printf("[ measured ] mid-message joins resynchronised in %d/20\n", good);
  EXPECT_GE(good, 19);
}

TEST(OokDecoderFraming, AnIdleGlitchIsNotACharacter) {
  // A lone short dip of an idle line frames as DEL (start bit, then all ones); it is not a
  // character, in either threshold mode. A real DEL still decodes.
  for (const bool centred : {false, true}) {
    const double f = 2000.0;
    std::vector<std::uint8_t> bits = encode_message("ok", FrameFormat::kUart7E2MsbFirst, 16, 40);
    const std::vector<std::uint8_t> del = encode_message("\x7F", FrameFormat::kUart7E2MsbFirst, 0, 40);
    bits.insert(bits.end(), del.begin(), del.end());
    // Signal at 8 sub-samples per bit, with a dip of 2/8 bit in the idle line after the DEL.
    std::vector<std::uint8_t> fine;
    for (const std::uint8_t b : bits) fine.insert(fine.end(), 8, b);
    const std::size_t dip = fine.size() - 20 * 8;
    fine[dip] = fine[dip + 1] = 0;
    const std::vector<PolarityEvent> ev = centred ? on_only_stream(fine, 8 * f, 200'000, 4'000, 5)
                                                  : std::vector<PolarityEvent>{};
    std::string text;
    if (centred) {
      text = decode_stream(ev, f, true);
    } else {
      // Balanced edges for the paper's thresholds: a burst of ON at each rise, OFF at each fall.
      std::vector<PolarityEvent> edges;
      for (std::size_t k = 1; k < fine.size(); ++k) {
        if (fine[k] == fine[k - 1]) continue;
        const auto t = static_cast<TimeUs>(static_cast<double>(k) * 1e6 / (8 * f));
        for (int i = 0; i < 30; ++i) edges.push_back({t + i, static_cast<std::int8_t>(fine[k] != 0 ? 1 : -1)});
      }
      text = decode_stream(edges, f, false);
    }
    if (centred) {
      // Known limit: after 40 idle bits the centred thresholds re-learn, and the real DEL that
      // follows is framed as a join and may be lost; what must hold is that the glitch is not a
      // character.
      EXPECT_EQ(text.substr(0, 2), "ok");
      EXPECT_LE(std::count(text.begin(), text.end(), '\x7F'), 1) << "'" << text << "'";
    } else {
      EXPECT_EQ(text, std::string("ok") + '\x7F');
    }
  }
}

// ------------------------------------------------------------------------------------------
// A very bright LED close by (emulated EVK4 at 2-5 m, 1 kHz). Its pixels answer a rising edge with
// a short ON burst but relax slowly after a falling edge: the OFF events come as a tail lasting
// ~2 bits, several times as many as the ON events of a rise, and the tail stops when the LED
// lights again. L then dips far below 0 after every fall (A- << -A+), the centred thresholds sit
// below 0, and in a long dark run L returns towards 0 once the tail has ended.

struct BrightLedSpec {
  std::uint64_t seed = 1;
  double bit_rate_hz = 1000.0;
  double on_events = 100.0;      ///< mean ON burst per rising edge
  double off_per_on = 3.0;       ///< OFF events per falling edge / ON events per rising edge
  double on_tau_bits = 0.05;     ///< exponential spread of the ON burst (bits)
  double off_tau_bits = 0.8;     ///< exponential spread of the OFF tail (bits): slow relaxation
  double latency_bits = 0.03;    ///< delay of both responses after the edge (bits)
  double noise_rate_hz = 2000.0; ///< background events per second, random polarity
};

std::vector<PolarityEvent> bright_led_events(const std::vector<std::uint8_t>& bits, const BrightLedSpec& s) {
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::bernoulli_distribution coin(0.5);
  const double T = 1e6 / s.bit_rate_hz;
  const double t0 = 1000.0;
  std::vector<std::pair<double, int>> edges;  // (time, new line state)
  int prev = 1;
  for (std::size_t k = 0; k < bits.size(); ++k) {
    const int b = bits[k] != 0 ? 1 : 0;
    if (b == prev) continue;
    prev = b;
    edges.emplace_back(t0 + static_cast<double>(k) * T + 0.01 * T * gauss(rng), b);
  }
  std::vector<PolarityEvent> out;
  auto emit = [&](double t, int p) {
    out.push_back(PolarityEvent{static_cast<TimeUs>(std::floor(t)), static_cast<std::int8_t>(p)});
  };
  std::exponential_distribution<double> fast(1.0 / (s.on_tau_bits * T));
  std::exponential_distribution<double> slow(1.0 / (s.off_tau_bits * T));
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const double te = edges[i].first + s.latency_bits * T;
    const double next = i + 1 < edges.size() ? edges[i + 1].first : std::numeric_limits<double>::infinity();
    if (edges[i].second != 0) {
      const int n = std::poisson_distribution<int>(s.on_events)(rng);
      for (int j = 0; j < n; ++j) emit(te + fast(rng), 1);
    } else {
      const int n = std::poisson_distribution<int>(s.on_events * s.off_per_on)(rng);
      for (int j = 0; j < n; ++j) {
        const double t = te + slow(rng);
        if (t < next) emit(t, -1);  // the tail ends when the LED lights again
      }
    }
  }
  const double t_end = t0 + static_cast<double>(bits.size()) * T;
  std::exponential_distribution<double> gap(s.noise_rate_hz * 1e-6);
  for (double t = t0 + gap(rng); t < t_end; t += gap(rng)) emit(t, coin(rng) ? 1 : -1);
  std::stable_sort(out.begin(), out.end(), [](const PolarityEvent& a, const PolarityEvent& b) { return a.t < b.t; });
  return out;
}

class OokDecoderBrightLed : public ::testing::TestWithParam<double> {};

TEST_P(OokDecoderBrightLed, LongDarkRunAfterASlowOffTailStaysDark) {
  // GIVEN text full of spaces (0100000: five 0s in a row) sent by a bright LED with slow OFF tails
  const double f = GetParam();
  const std::string text = "The farthest known star ever observed from Earth is called Earendel, and the light we see";
  const std::vector<std::uint8_t> bits = encode_message(text, FrameFormat::kUart7E2MsbFirst, 20, 20);
  for (const std::uint64_t seed : {1U, 2U, 3U, 4U}) {
    BrightLedSpec s;
    s.seed = seed;
    s.bit_rate_hz = f;
    // WHEN the tracked pipeline's decoder (centred thresholds) decodes it
    const std::string got = decode_stream(bright_led_events(bits, s), f, true);
    // THEN the 0s of a long dark run stay 0s: L returning to 0 after the tail is not a rising
    // edge (before the fix a space came out as '#', 0100011, and most words were lost)
    const TextScore sc = score_text(text, got);
    EXPECT_GE(sc.character_accuracy, 0.97) << "f " << f << " seed " << seed << ": '" << got << "'";
    EXPECT_GE(sc.word_accuracy, 0.9) << "f " << f << " seed " << seed << ": '" << got << "'";
    EXPECT_EQ(std::count(got.begin(), got.end(), '#'), 0) << "f " << f << " seed " << seed << ": '" << got << "'";
  }
}

TEST_P(OokDecoderBrightLed, BurstAfterALongDarkRunIsNotAFallingEdge) {
  // GIVEN a moving LED (ON events at a steady rate while lit: L holds c r / alpha) whose pixels,
  // fully relaxed after a long dark run, answer the next rising edge with a burst of ON events
  // that lifts L far above that level; first 2-0/5-1 runs to learn from, then 6-0/6-1 runs
  const double f = GetParam();
  const double T = 1e6 / f;
  std::vector<std::uint8_t> bits(20, 1);
  for (int r = 0; r < 12; ++r) {
    bits.insert(bits.end(), 2, 0);
    bits.insert(bits.end(), 5, 1);
  }
  for (int r = 0; r < 4; ++r) {
    bits.insert(bits.end(), 6, 0);
    bits.insert(bits.end(), 6, 1);
  }
  int transitions = 0;
  for (std::size_t k = 1; k < bits.size(); ++k) transitions += bits[k] != bits[k - 1] ? 1 : 0;
  const double rate_per_us = 0.2 * f / 1000.0;  // the same L in every bit-rate case
  const OokDecoder::Config cfg = [&] {
    OokDecoder::Config c;
    c.bit_rate_hz = f;
    c.centred_thresholds = true;
    c.trace_capacity = 1 << 20;
    return c;
  }();
  const double held = cfg.contrast * rate_per_us / (2.0 * std::numbers::pi * cfg.corner_fraction / T);
  for (const std::uint64_t seed : {1U, 2U, 3U, 4U}) {
    std::mt19937_64 rng(seed);
    std::vector<PolarityEvent> ev;
    std::exponential_distribution<double> gap(rate_per_us);
    for (double t = gap(rng); t < static_cast<double>(bits.size()) * T; t += gap(rng)) {
      if (bits[static_cast<std::size_t>(t / T)] != 0) ev.push_back({static_cast<TimeUs>(t), 1});
    }
    std::exponential_distribution<double> spread(1.0 / (0.1 * T));
    int dark = 0;
    for (std::size_t k = 0; k < bits.size(); ++k) {
      if (bits[k] == 0) {
        ++dark;
        continue;
      }
      if (dark >= 4) {
        const int n = std::poisson_distribution<int>(300)(rng);
        for (int i = 0; i < n; ++i) ev.push_back({static_cast<TimeUs>(static_cast<double>(k) * T + spread(rng)), 1});
      }
      dark = 0;
    }
    std::stable_sort(ev.begin(), ev.end(), [](const PolarityEvent& a, const PolarityEvent& b) { return a.t < b.t; });
    // WHEN it is decoded with the centred thresholds
    OokDecoder d(cfg);
    d.accept(ev);
    d.finish();
    // THEN every transition is one edge (plus the first rise from the unknown state): L settling
    // from a burst is not the LED switching off, because the off threshold stays below the level
    // the lit LED holds (before the fix each burst left a false fall and rise)
    EXPECT_EQ(d.stats().edges, static_cast<std::uint64_t>(transitions + 1)) << "f " << f << " seed " << seed;
    double highest_off = -1e9;
    for (const SignalSample& smp : d.trace()) highest_off = std::max(highest_off, static_cast<double>(smp.theta_off));
    EXPECT_LT(highest_off, held) << "f " << f << " seed " << seed;
  }
}

INSTANTIATE_TEST_SUITE_P(OokBitRates, OokDecoderBrightLed, ::testing::Values(1000.0, 5000.0, 10000.0),
                         [](const ::testing::TestParamInfo<double>& i) {
                           return std::to_string(static_cast<int>(i.param)) + "Hz";
                         });

}  // namespace
}  // namespace evlink::estimator
