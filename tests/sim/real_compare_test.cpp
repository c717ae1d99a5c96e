// Sim-to-real comparison: the statistics on a hand-built stream, the pooling box, an emulated
// twin against itself, and the CI band on the two Wang et al. recordings (shared data).
#include "evlink/sim/real_compare.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/estimator/framing.hpp"
#include "evlink/io/pooled_csv.hpp"
#include "evlink/sim/scenario_loader.hpp"
#include "testing/shared_data.hpp"

namespace evlink::sim {
namespace {

namespace fs = std::filesystem;
const fs::path kReal = fs::path(EVLINK_SOURCE_DIR) / "scenarios" / "real";

using estimator::PolarityEvent;

TEST(RealCompare, MeasuresCountsRatiosAndQuarterBitBins) {
  // 1000 bit/s (T = 1000 µs), 4 bits = 16 quarter bins of 250 µs starting at t0 = 10 000 µs.
  // Bin k holds k % 4 events (bins 0, 4, 8, 12 empty): 24 events, ON every third one.
  const TimeUs t0 = 10'000;
  std::vector<PolarityEvent> ev{{9'999, 1}};  // before the span: ignored
  int n = 0;
  for (int k = 0; k < 16; ++k) {
    for (int i = 0; i < k % 4; ++i) {
      ev.push_back({t0 + k * 250 + 10 * i, static_cast<std::int8_t>(n++ % 3 == 0 ? 1 : -1)});
    }
  }
  ev.push_back({t0 + 4'000, 1});  // at the end of the span: excluded
  estimator::OokDecoder::Config dec;
  dec.bit_rate_hz = 1000.0;  // known rate: the decoder's trace starts with the first event
  const PooledStreamStats s = measure_pooled(ev, t0, 1000.0, 4, "", dec);
  EXPECT_EQ(s.events, 24u);
  EXPECT_DOUBLE_EQ(s.span_s, 0.004);
  EXPECT_DOUBLE_EQ(s.event_rate_eps, 6000.0);
  EXPECT_DOUBLE_EQ(s.events_per_bit, 6.0);
  EXPECT_DOUBLE_EQ(s.on_off_ratio, 8.0 / 16.0);
  EXPECT_DOUBLE_EQ(s.quarter_bin_mean, 1.5);
  EXPECT_DOUBLE_EQ(s.quarter_bin_empty_fraction, 0.25);
  // Sorted bins: 0 ×4, 1 ×4, 2 ×4, 3 ×4; nearest rank over 15 steps.
  EXPECT_DOUBLE_EQ(s.quarter_bin_percentiles[0], 0.0);  // rank 2
  EXPECT_DOUBLE_EQ(s.quarter_bin_percentiles[2], 2.0);  // rank 8
  EXPECT_DOUBLE_EQ(s.quarter_bin_percentiles[5], 3.0);  // rank 15
  EXPECT_GT(s.level_p99, 0.0);
  EXPECT_LT(s.level_p01, 0.0);
  EXPECT_THROW((void)measure_pooled(ev, t0, 0.0, 4, "", dec), ConfigError);
}

TEST(RealCompare, ProfilesAverageTheResponseToIsolatedEdges) {
  // GIVEN 1000 bit/s from t0 = 5000 µs, the line 1111 0000 1111 0000 1111 (isolated edges at
  // bits 4 (fall), 8 (rise), 12 (fall), 16 (rise)), each rise answered by ON events 100 and 200 µs
  // after it, each fall by one OFF event 300 µs after it, plus one ON event inside bit 0
  const TimeUs t0 = 5'000;
  const std::vector<std::uint8_t> line{1, 1, 1, 1, 0, 0, 0, 0, 1, 1, 1, 1, 0, 0, 0, 0, 1, 1, 1, 1};
  std::vector<PolarityEvent> ev{{t0 + 10, 1}};
  for (int i = 4; i <= 16; i += 4) {
    const TimeUs edge = t0 + 1000 * i;
    if (line[static_cast<std::size_t>(i)] != 0) {
      ev.push_back({edge + 100, 1});
      ev.push_back({edge + 200, 1});
    } else {
      ev.push_back({edge + 300, -1});
    }
  }
  // WHEN its curves are taken over the 20 bits
  const PooledProfiles p = pooled_profiles(ev, t0, 1000.0, line.size(), line);
  // THEN two rises and two falls are averaged (bit 4's fall has only two bits before it: counted;
  // bit 16's rise has its four bits), each in its eighth-of-a-bit bin counted from one bit before
  EXPECT_EQ(p.edge_count[0], 2u);
  EXPECT_EQ(p.edge_count[1], 2u);
  ASSERT_EQ(p.edge_profile[0].size(), static_cast<std::size_t>(PooledProfiles::kEdgeBins));
  double rise_sum = 0.0;
  double fall_sum = 0.0;
  for (int k = 0; k < PooledProfiles::kEdgeBins; ++k) {
    const auto u = static_cast<std::size_t>(k);
    rise_sum += p.edge_profile[0][u];
    fall_sum += p.edge_profile[1][u];
  }
  EXPECT_DOUBLE_EQ(p.edge_profile[0][8], 1.0);   // +100 µs: bin 8 + 0.8
  EXPECT_DOUBLE_EQ(p.edge_profile[0][9], 1.0);   // +200 µs: bin 8 + 1.6
  EXPECT_DOUBLE_EQ(p.edge_profile[1][10], 1.0);  // +300 µs: bin 8 + 2.4, OFF only
  EXPECT_DOUBLE_EQ(rise_sum, 2.0);               // ON events only, per edge
  EXPECT_DOUBLE_EQ(fall_sum, 1.0);
  // The rate trace holds every event once, the histograms sum to one.
  ASSERT_EQ(p.rate_eps.size(), 4 * line.size());
  double events = 0.0;
  for (double r : p.rate_eps) events += r * 250e-6;
  EXPECT_NEAR(events, static_cast<double>(ev.size()), 1e-9);
  double bins = 0.0;
  for (double h : p.bin_histogram) bins += h;
  EXPECT_NEAR(bins, 1.0, 1e-12);
  // 80 quarter bins: the two rises' first quarters hold 2 events, three quarters hold 1.
  ASSERT_EQ(p.bin_histogram.size(), 3u);
  EXPECT_NEAR(p.bin_histogram[0], 75.0 / 80.0, 1e-12);
  EXPECT_NEAR(p.bin_histogram[1], 3.0 / 80.0, 1e-12);
  EXPECT_NEAR(p.bin_histogram[2], 2.0 / 80.0, 1e-12);
  double bits = 0.0;
  for (double h : p.bit_histogram) bits += h;
  EXPECT_NEAR(bits, 1.0, 1e-12);
  EXPECT_EQ(p.bit_histogram_width, 1);
  EXPECT_NEAR(p.bit_histogram[2], 2.0 / 20.0, 1e-12);  // the rises' bits hold 2 events each
}

TEST(RealCompare, EstimatedBitRateUndoesAClockOffset) {
  // GIVEN 100 seeded pooled streams: a random 60-character message (7E2), a nominal rate in
  // [300, 5000] bit/s, a clock offset in ±2000 ppm, each edge answered by 6 events of its
  // polarity spread over the half bit after it, and background events of both polarities
  std::mt19937_64 rng(20261218);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    std::string text;
    for (int i = 0; i < 60; ++i) text.push_back(static_cast<char>(32 + static_cast<int>(u01(rng) * 95.0)));
    const std::vector<std::uint8_t> line = estimator::encode_text(text);
    const double nominal = 300.0 + 4700.0 * u01(rng);
    const double ppm = -2000.0 + 4000.0 * u01(rng);
    const double period = 1e6 / nominal * (1.0 + ppm * 1e-6);
    const double t0 = 50'000.0;
    std::vector<PolarityEvent> ev;
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == line[i - 1]) continue;
      for (int k = 0; k < 6; ++k) {
        const double t = t0 + (static_cast<double>(i) + 0.5 * u01(rng)) * period;
        ev.push_back({static_cast<TimeUs>(std::floor(t)), static_cast<std::int8_t>(line[i] != 0 ? 1 : -1)});
      }
    }
    const std::size_t background = ev.size() / 4;
    for (std::size_t k = 0; k < background; ++k) {
      const double t = t0 + u01(rng) * static_cast<double>(line.size()) * period;
      ev.push_back({static_cast<TimeUs>(std::floor(t)), static_cast<std::int8_t>(u01(rng) < 0.5 ? 1 : -1)});
    }
    std::sort(ev.begin(), ev.end(), [](const PolarityEvent& a, const PolarityEvent& b) { return a.t < b.t; });
    // WHEN the rate is estimated from the nominal one
    const double est = estimate_bit_rate(ev, static_cast<TimeUs>(t0), nominal, line);
    // THEN its bit grid stays within a tenth of a bit of the true one up to the last bit
    const double drift_bits = std::abs(1e6 / est - period) * static_cast<double>(line.size()) / period;
    EXPECT_LT(drift_bits, 0.1) << "trial " << trial << ": " << nominal << " bit/s, " << ppm << " ppm, estimated "
                               << (nominal / est - 1.0) * 1e6 << " ppm";
  }
  EXPECT_THROW((void)estimate_bit_rate({}, 0, 0.0, {}), ConfigError);
}

TEST(RealCompare, WithinFactor) {
  EXPECT_TRUE(within_factor(10.0, 14.9, 1.5));
  EXPECT_TRUE(within_factor(10.0, 6.7, 1.5));
  EXPECT_FALSE(within_factor(10.0, 15.1, 1.5));
  EXPECT_FALSE(within_factor(10.0, 6.6, 1.5));
  EXPECT_TRUE(within_factor(0.0, 0.0, 1.5));
  EXPECT_FALSE(within_factor(0.0, 1.0, 1.5));
  EXPECT_FALSE(within_factor(1.0, 0.0, 1.5));
}

TEST(RealCompare, BoxIsCentredOnTheBeaconPixelAndClipped) {
  const std::string yaml = R"(schema: 1
transmitters:
  - led: bright
    motion: {type: static, position_px: [640, 360], range_m: 10}
)";
  const Scenario centred = ScenarioDocument::from_string(yaml, "t.yaml").load();
  const PixelBox b = beacon_box(centred, 7);
  EXPECT_EQ(b.x0, 637);
  EXPECT_EQ(b.x1, 643);
  EXPECT_EQ(b.y0, 357);
  EXPECT_EQ(b.y1, 363);
  std::string corner_yaml = yaml;
  corner_yaml.replace(corner_yaml.find("[640, 360]"), 10, "[1, 1]");
  const PixelBox c = beacon_box(ScenarioDocument::from_string(corner_yaml, "t.yaml").load(), 7);
  EXPECT_EQ(c.x0, 0);
  EXPECT_EQ(c.x1, 4);
  EXPECT_EQ(c.y0, 0);
  EXPECT_EQ(c.y1, 4);
  RealCompareConfig even;
  even.region_px = 6;
  EXPECT_THROW(even.validate(), ConfigError);
}

// An emulated recording (another noise seed, cut at its message start and shifted by 1 s, as the
// recordings start inside the transmission) of the same scenario must match it within a tight band.
TEST(RealCompare, EmulatedTwinMatchesItself) {
  const Scenario s = load_scenario(kReal / "wang2022_3125hz_30m.yaml");
  ScenarioDocument other = ScenarioDocument::from_file(kReal / "wang2022_3125hz_30m.yaml");
  other.apply_override("seed=4242");
  const Scenario s2 = other.load();
  ASSERT_NE(s.emulator_config.pixel.seed, s2.emulator_config.pixel.seed);
  constexpr std::size_t kBits = 220;
  const auto end = static_cast<TimeUs>(first_message_start_us(s2) + (kBits + 2) * 1e6 / 3125.0);
  const auto start = static_cast<TimeUs>(first_message_start_us(s2));
  std::vector<PolarityEvent> recording;
  for (const PolarityEvent& e : simulate_pooled(s2, end, 7)) {
    if (e.t >= start) recording.push_back(e);
  }
  ASSERT_GT(recording.size(), 1000u);
  for (PolarityEvent& e : recording) e.t += 1'000'000;
  RealCompareConfig cfg;
  cfg.bits = kBits;
  const RealComparison c = compare_real(s, recording, cfg);
  // No later message start in the excerpt: it is analysed from its first event, the start bit
  // plus the pixels' latency (tens of µs).
  EXPECT_NEAR(static_cast<double>(c.real_t0_us - 1'000'000), first_message_start_us(s), 100.0);
  for (const ComparedStatistic& st : compared_statistics(c)) {
    if (st.banded) {
      EXPECT_TRUE(within_factor(st.real, st.sim, 1.15)) << st.name << ": " << st.real << " vs " << st.sim;
    }
  }
  EXPECT_GT(c.sim.character_accuracy, 0.9);
  // The emulated "recording" has no clock offset: the measured rate is the nominal one (to the
  // resolution of 220 bits, 1/(4 · 220) of a bit per bit).
  EXPECT_NEAR(c.real_bit_rate_hz, 3125.0, 3125.0 / (4.0 * kBits));
}

// CI band (docs/sim-to-real.md): the calibrated twins stay within a factor 1.5 of the real
// recordings on an excerpt of 330 bits (30 characters) of each.
TEST(RealCompare, RealRecordingsStayInTheirBand) {
  EVLINK_REQUIRE_SHARED(msg, "wang2022/message.txt");
  ASSERT_EQ(testing::read_file(msg), load_scenario(kReal / "wang2022_504hz_100m.yaml").transmitters[0].message);
  for (const std::string& name : std::vector<std::string>{"504hz_100m", "3125hz_30m"}) {
    SCOPED_TRACE(name);
    EVLINK_REQUIRE_SHARED(path, "wang2022/" + name + ".csv.gz");
    const std::vector<io::PooledEvent> pooled = io::parse_pooled_csv(testing::read_file(path), path.string());
    std::vector<PolarityEvent> real;
    real.reserve(pooled.size());
    for (const io::PooledEvent& e : pooled) real.push_back({e.t, e.polarity});
    RealCompareConfig cfg;
    cfg.bits = 330;
    const RealComparison c = compare_real(load_scenario(kReal / ("wang2022_" + name + ".yaml")), real, cfg);
    int banded = 0;
    for (const ComparedStatistic& st : compared_statistics(c)) {
      if (!st.banded) continue;
      ++banded;
      EXPECT_TRUE(within_factor(st.real, st.sim, 1.5)) << st.name << ": real " << st.real << ", sim " << st.sim;
    }
    EXPECT_GE(banded, 14);
    // Both recordings start inside a message: the span starts at the next message start.
    EXPECT_GT(c.real_t0_us, real.front().t + 100'000);
    EXPECT_GT(c.real.character_accuracy, 0.9);  // the excerpt is the message's start, not a tail
  }
}

}  // namespace
}  // namespace evlink::sim
