// Bit schedule and modulation: bits ⇄ text round trip, schedule layout, ramps.
#include "evlink/sim/transmitter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "evlink/core/error.hpp"

namespace evlink::sim {
namespace {

using estimator::FrameFormat;

// Reference decoding of the documented framings (data/wang2022/README.md): start 0, data, (even
// parity), stop bits 1. Independent of the framing module, so it checks the transmitter.
std::string decode(const std::vector<int>& bits, FrameFormat f) {
  const int n = f == FrameFormat::kUart7E2MsbFirst ? 11 : 10;
  std::string out;
  for (std::size_t k = 0; k + n <= bits.size(); k += static_cast<std::size_t>(n)) {
    EXPECT_EQ(bits[k], 0) << "start bit";
    int c = 0;
    if (f == FrameFormat::kUart7E2MsbFirst) {
      int parity = 0;
      for (int i = 0; i < 7; ++i) {
        c = (c << 1) | bits[k + 1 + static_cast<std::size_t>(i)];
        parity ^= bits[k + 1 + static_cast<std::size_t>(i)];
      }
      EXPECT_EQ(bits[k + 8], parity) << "even parity";
      EXPECT_EQ(bits[k + 9], 1);
      EXPECT_EQ(bits[k + 10], 1);
    } else {
      for (int i = 0; i < 8; ++i) c |= bits[k + 1 + static_cast<std::size_t>(i)] << i;
      EXPECT_EQ(bits[k + 9], 1);
    }
    out += static_cast<char>(c);
  }
  return out;
}

TEST(Transmitter, BitsSampledFromTheLightDecodeToTheMessage) {
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> ch(32, 126);
  std::uniform_int_distribution<int> len(1, 24);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 1000; ++trial) {
    Transmitter::Config c;
    c.framing = trial % 2 == 0 ? FrameFormat::kUart7E2MsbFirst : FrameFormat::kUart8N1LsbFirst;
    c.bit_rate_hz = 500.0 + 20000.0 * u(rng);
    const double period = 1e6 / c.bit_rate_hz;
    c.rise_time_us = 0.4 * period * u(rng);
    c.fall_time_us = 0.4 * period * u(rng);
    c.message.clear();
    for (int i = len(rng); i > 0; --i) c.message += static_cast<char>(ch(rng));
    c.lead_in_us = 1000.0 * u(rng);
    c.idle_gap_us = 1000.0 * u(rng);
    c.repeats = 1 + trial % 3;
    c.end_us = 1e7;
    const Transmitter tx(c);
    ASSERT_EQ(tx.repeat_count(), c.repeats);
    for (int r = 0; r < tx.repeat_count(); ++r) {
      std::vector<int> bits;
      for (std::size_t k = 0; k < tx.frame_bits().size(); ++k) {
        // The light at the end of each bit (after the ramp) carries the bit.
        const double t = tx.message_starts()[static_cast<std::size_t>(r)] + (static_cast<double>(k) + 0.95) * period;
        bits.push_back(tx.modulation(t) > 0.5 ? 1 : 0);
        EXPECT_EQ(tx.position(t).bit_index, static_cast<int>(k));
        EXPECT_EQ(tx.position(t).char_index, static_cast<int>(k) / tx.bits_per_char());
      }
      ASSERT_EQ(decode(bits, c.framing), c.message) << "trial " << trial;
    }
  }
}

TEST(Transmitter, ScheduleHasLeadInRepeatsAndGaps) {
  Transmitter::Config c;
  c.bit_rate_hz = 1000.0;
  c.message = "AB";
  c.repeats = 3;
  c.lead_in_us = 5000.0;
  c.idle_gap_us = 2000.0;
  const Transmitter tx(c);
  ASSERT_EQ(tx.bits_per_char(), 11);
  ASSERT_EQ(tx.frame_bits().size(), 22u);
  ASSERT_EQ(tx.repeat_count(), 3);
  for (int r = 0; r < 3; ++r) EXPECT_DOUBLE_EQ(tx.message_starts()[static_cast<std::size_t>(r)], 5000.0 + r * 24000.0);
  EXPECT_EQ(tx.bit_edges().size(), 3u * 23u);
  // Idle (high) during lead-in and gaps, start bit low right after.
  EXPECT_EQ(tx.modulation(4999.0), 1.0);
  EXPECT_FALSE(tx.position(4999.0).in_frame);
  EXPECT_EQ(tx.position(5000.0).bit_index, 0);
  EXPECT_EQ(tx.position(5000.0).level, 0);
  EXPECT_EQ(tx.position(5000.0 + 22000.0 + 1.0).bit_index, -1);
  EXPECT_EQ(tx.position(5000.0 + 22000.0 + 1.0).repeat, 0);
  EXPECT_EQ(tx.position(29000.0 + 1500.0).repeat, 1);
  EXPECT_EQ(tx.position(29000.0 + 1500.0).bit_index, 1);
}

TEST(Transmitter, RepeatsZeroFillsTheDuration) {
  Transmitter::Config c;
  c.bit_rate_hz = 10000.0;
  c.message = "x";
  c.repeats = 0;
  c.lead_in_us = 100.0;
  c.idle_gap_us = 900.0;
  c.end_us = 10'050.0;
  const Transmitter tx(c);
  // stride = 11 × 100 + 900 = 2000 µs: starts 100, 2100, …, 8100 (the next, 10100, is past the end).
  EXPECT_EQ(tx.repeat_count(), 5);
}

TEST(Transmitter, RampsAreLinearBoundedAndContinuous) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 60; ++trial) {
    Transmitter::Config c;
    c.bit_rate_hz = 2000.0 + 8000.0 * u(rng);
    const double period = 1e6 / c.bit_rate_hz;
    c.rise_time_us = period * u(rng);
    c.fall_time_us = period * u(rng);
    c.message = "Uu";
    c.idle_level = trial % 2;
    const Transmitter tx(c);
    double prev = tx.modulation(0.0);
    const double step = period / 97.0;
    const double max_slope = 1.0 / std::max(1e-9, std::min(c.rise_time_us, c.fall_time_us));
    for (double t = 0.0; t < tx.bit_edges().back() + 2 * period; t += step) {
      const double m = tx.modulation(t);
      ASSERT_GE(m, 0.0);
      ASSERT_LE(m, 1.0);
      ASSERT_LE(std::abs(m - prev), max_slope * step * (1.0 + 1e-9) + 1e-12) << "trial " << trial << " t " << t;
      prev = m;
    }
    for (std::size_t k = 1; k < tx.breakpoints().size(); ++k) ASSERT_LT(tx.breakpoints()[k - 1], tx.breakpoints()[k]);
  }
}

TEST(Transmitter, StepModulationWithZeroRampTime) {
  Transmitter::Config c;
  c.rise_time_us = 0.0;
  c.fall_time_us = 0.0;
  c.message = "A";
  c.lead_in_us = 1000.0;
  const Transmitter tx(c);
  EXPECT_EQ(tx.modulation(999.999), 1.0);
  EXPECT_EQ(tx.modulation(1000.0), 0.0);  // right-continuous: the start bit begins at its edge
}

TEST(Transmitter, InvalidConfigNamesFieldAndUnit) {
  Transmitter::Config c;
  c.bit_rate_hz = 0.5;
  try {
    const Transmitter tx(c);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "bit_rate_hz");
    EXPECT_NE(std::string(e.what()).find("Hz"), std::string::npos);
  }
  c = Transmitter::Config{};
  c.rise_time_us = 1e6;
  EXPECT_THROW(Transmitter{c}, ConfigError);
}

}  // namespace
}  // namespace evlink::sim
