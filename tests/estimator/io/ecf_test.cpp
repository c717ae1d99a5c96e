#include "evlink/io/ecf.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

#include "evlink/core/error.hpp"
#include "testing/generators.hpp"

namespace evlink::io {
namespace {

constexpr EcfMode kModes[] = {EcfMode::kYsXsPsPacked, EcfMode::kXsPsPacked, EcfMode::kMaskedXs};

std::vector<Event> decode(std::span<const std::uint8_t> buf) {
  std::vector<Event> out;
  ecf_decode(buf, out, "test.ecf", 0);
  return out;
}

void expect_round_trip(const std::vector<Event>& events, EcfMode mode) {
  const auto buf = ecf_encode(events, mode);
  const EcfHeader h = ecf_read_header(buf, "test.ecf", 0);
  EXPECT_EQ(h.events, events.size());
  if (mode != EcfMode::kAuto) {
    EXPECT_EQ(h.mode, mode);
  }
  EXPECT_EQ(decode(buf), events);
}

// Row-sorted dense stream: long runs of neighbouring pixels on one row, as a vectorising sensor
// readout produces (the case masked xs exist for).
std::vector<Event> dense_rows(std::uint64_t seed, std::size_t count) {
  std::mt19937_64 rng(seed);
  std::vector<Event> out;
  TimeUs t = 1000;
  while (out.size() < count) {
    const auto y = static_cast<std::uint16_t>(rng() % 720);
    auto x = static_cast<std::uint16_t>(rng() % 600);
    const int p = static_cast<int>(rng() % 2);
    for (int k = 0; k < 60 && out.size() < count; ++k) {
      out.push_back(make_event(t, x, y, (rng() % 8 == 0) ? 1 - p : p));
      x = static_cast<std::uint16_t>(x + 1 + rng() % 3);
    }
    t += static_cast<TimeUs>(rng() % 3);
  }
  return out;
}

TEST(Ecf, RoundTripRandomStreamsInEveryMode) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const auto events = testing::random_stream({.seed = seed, .count = 20'000});
    for (std::size_t begin = 0; begin < events.size(); begin += 16384) {
      const std::vector<Event> chunk(events.begin() + static_cast<std::ptrdiff_t>(begin),
                                     events.begin() + static_cast<std::ptrdiff_t>(std::min(events.size(), begin + 16384)));
      for (const EcfMode mode : kModes) expect_round_trip(chunk, mode);
      expect_round_trip(chunk, EcfMode::kAuto);
    }
  }
}

TEST(Ecf, RoundTripDenseRowsInEveryMode) {
  const auto events = dense_rows(7, 16384);
  for (const EcfMode mode : kModes) expect_round_trip(events, mode);
  EXPECT_EQ(ecf_choose_mode(events), EcfMode::kMaskedXs);
  // Masks pay off on such rows: the masked buffer is the smallest.
  EXPECT_LT(ecf_encode(events, EcfMode::kMaskedXs).size(), ecf_encode(events, EcfMode::kXsPsPacked).size());
}

TEST(Ecf, AutoModeFollowsTheRowStatistics) {
  // Scattered pixels: consecutive events almost never share a row.
  const auto scattered = testing::random_stream({.seed = 3, .count = 8000, .p_run = 0.0});
  EXPECT_EQ(ecf_choose_mode(scattered), EcfMode::kYsXsPsPacked);
  // Rows shared but pixels far apart: packed (x, p) with run-length ys.
  std::vector<Event> rows;
  for (int i = 0; i < 8000; ++i) {
    rows.push_back(make_event(i / 16, static_cast<std::uint16_t>((i * 37) % 1280), static_cast<std::uint16_t>(i / 16 % 720),
                              i % 2));
  }
  EXPECT_EQ(ecf_choose_mode(rows), EcfMode::kXsPsPacked);
  expect_round_trip(rows, EcfMode::kAuto);
}

TEST(Ecf, EqualTimestampBurstsAndLongRuns) {
  // One timestamp, row and polarity for a full buffer: every run length takes its 16-bit form.
  std::vector<Event> burst(kEcfMaxEvents, make_event(123456789, 100, 200, 1));
  for (std::size_t i = 0; i < burst.size(); ++i) burst[i].x = static_cast<std::uint16_t>(i % 2048);
  for (const EcfMode mode : kModes) expect_round_trip(burst, mode);

  // Runs of exactly the lengths where the short forms end (14/15, 30/31, 126/127).
  std::vector<Event> edges;
  TimeUs t = 0;
  for (const std::size_t len : {1u, 14u, 15u, 16u, 30u, 31u, 32u, 126u, 127u, 128u, 300u}) {
    for (std::size_t k = 0; k < len; ++k) {
      edges.push_back(make_event(t, static_cast<std::uint16_t>(k % 2048), static_cast<std::uint16_t>(len % 720),
                                 static_cast<int>(len % 2)));
    }
    t += 1;
  }
  for (const EcfMode mode : kModes) expect_round_trip(edges, mode);
}

TEST(Ecf, BigTimeDeltas) {
  constexpr TimeUs kMax = std::numeric_limits<TimeUs>::max();
  const std::vector<TimeUs> times = {0,
                                     14,
                                     15,
                                     16,
                                     255,
                                     256,
                                     (TimeUs{1} << 32) - 1,
                                     TimeUs{1} << 32,
                                     (TimeUs{1} << 32) + 17,
                                     TimeUs{1} << 40,
                                     (TimeUs{1} << 40) + (TimeUs{1} << 36),
                                     TimeUs{1} << 62,
                                     kMax - 1,
                                     kMax,
                                     kMax};
  std::vector<Event> events;
  for (std::size_t i = 0; i < times.size(); ++i) {
    events.push_back(make_event(times[i], static_cast<std::uint16_t>(i), static_cast<std::uint16_t>(2 * i), 1));
  }
  for (const EcfMode mode : kModes) expect_round_trip(events, mode);

  // A large time origin with later small steps.
  const auto shifted = testing::random_stream({.seed = 11, .count = 3000, .t0 = TimeUs{1} << 50});
  for (const EcfMode mode : kModes) expect_round_trip(shifted, mode);
}

TEST(Ecf, CoordinateLimitsAndEmptyBuffer) {
  const std::vector<Event> corners = {make_event(5, 0, 0, 0), make_event(5, kEcfMaxCoordinate, 0, 1),
                                      make_event(6, 0, kEcfMaxCoordinate, 1),
                                      make_event(6, kEcfMaxCoordinate, kEcfMaxCoordinate, 0),
                                      make_event(7, 2042, kEcfMaxCoordinate, 0),
                                      make_event(7, kEcfMaxCoordinate, kEcfMaxCoordinate, 0)};
  for (const EcfMode mode : kModes) expect_round_trip(corners, mode);
  for (const EcfMode mode : kModes) expect_round_trip({}, mode);
}

// Hand-built from the format description, independent of the encoder: masked xs with a mask.
TEST(Ecf, DecodesAHandBuiltMaskedBuffer) {
  const std::vector<std::uint8_t> buf = {
      0x0C, 0x00, 0x00, 0x00,                          // 3 events, no mode bit (masked)
      100,  0,    0,    0,    0, 0, 0, 0,              // t0 = 100
      0x03,                                            // +0 us, 3 events
      0xA3, 0x00,                                      // y = 5, 3 events
      0x49, 0x01,                                      // x = 10, mask 0b01001 -> x+2, x+5
      0x82, 0x01,                                      // 2 x ON, 1 x OFF
  };
  const std::vector<Event> expected = {make_event(100, 10, 5, 1), make_event(100, 12, 5, 1), make_event(100, 15, 5, 0)};
  EXPECT_EQ(decode(buf), expected);
}

// Hand-built: a 0xF-prefixed time delta and packed (y, x, p).
TEST(Ecf, DecodesAHandBuiltPackedBufferWithLongDelta) {
  // v = y << 12 | x << 1 | p for (x=1,y=2,p=1), (x=3,y=4,p=0): 0x002003, 0x004006.
  const std::uint32_t v0 = 0x002003;
  const std::uint32_t v1 = 0x004006;
  const std::uint32_t a = (v0 << 8) | (v1 & 0xFF);
  const std::uint32_t b = (v1 >> 8) << 16;
  const std::uint32_t c = 0;
  std::vector<std::uint8_t> buf = {0x0A, 0x00, 0x00, 0x00,  // 2 events, bit 1
                                   7,    0,    0,    0,    0, 0, 0, 0,
                                   0x01,                    // t = 7, 1 event
                                   0xF4, 0xF2, 0x01};       // +0x24 us, then +0 us, 1 event
  for (const std::uint32_t w : {a, b, c}) {
    for (int i = 0; i < 4; ++i) buf.push_back(static_cast<std::uint8_t>(w >> (8 * i)));
  }
  const std::vector<Event> expected = {make_event(7, 1, 2, 1), make_event(7 + 0x24, 3, 4, 0)};
  EXPECT_EQ(decode(buf), expected);
}

TEST(Ecf, AppendsAndRestoresOnError) {
  const auto a = testing::random_stream({.seed = 5, .count = 100});
  const auto b = testing::random_stream({.seed = 6, .count = 50});
  std::vector<Event> out;
  ecf_decode(ecf_encode(a), out, "", 0);
  ecf_decode(ecf_encode(b), out, "", 0);
  ASSERT_EQ(out.size(), 150u);
  EXPECT_TRUE(std::equal(a.begin(), a.end(), out.begin()));
  EXPECT_TRUE(std::equal(b.begin(), b.end(), out.begin() + 100));

  auto bad = ecf_encode(a);
  bad.pop_back();
  EXPECT_THROW(ecf_decode(bad, out, "", 0), FormatError);
  EXPECT_EQ(out.size(), 150u);
}

TEST(Ecf, EncoderRefusesWhatItCannotStore) {
  EXPECT_THROW((void)ecf_encode(std::vector<Event>(kEcfMaxEvents + 1)), Error);
  EXPECT_THROW((void)ecf_encode(std::vector<Event>{make_event(0, 2048, 0, 0)}), Error);
  EXPECT_THROW((void)ecf_encode(std::vector<Event>{make_event(0, 0, 2048, 0)}), Error);
  EXPECT_THROW((void)ecf_encode(std::vector<Event>{make_event(5, 0, 0, 0), make_event(4, 0, 0, 0)}), Error);
  EXPECT_THROW((void)ecf_encode(std::vector<Event>{make_event(-1, 0, 0, 0)}), Error);
  EXPECT_THROW((void)ecf_encode(std::vector<Event>{Event{1, 1, 2, 0, 0}}), Error);
}

TEST(Ecf, TruncationAtEveryOffsetThrowsWithTheOffset) {
  const auto events = dense_rows(2, 300);
  for (const EcfMode mode : kModes) {
    const auto full = ecf_encode(events, mode);
    for (std::size_t cut = 0; cut < full.size(); ++cut) {
      const std::vector<std::uint8_t> part(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(cut));
      std::vector<Event> out;
      try {
        ecf_decode(part, out, "cut.ecf", 1000);
        ADD_FAILURE() << "cut at " << cut << " decoded";
      } catch (const FormatError& e) {
        EXPECT_EQ(e.file(), "cut.ecf");
        EXPECT_GE(e.offset(), 1000u);
        EXPECT_LE(e.offset(), 1000u + cut);
        EXPECT_TRUE(out.empty());
      }
    }
  }
}

TEST(Ecf, WrongCountsAndTrailingBytesThrow) {
  const auto events = testing::random_stream({.seed = 9, .count = 500});
  for (const EcfMode mode : kModes) {
    const auto good = ecf_encode(events, mode);
    auto more = good;
    more.push_back(0);
    EXPECT_THROW((void)decode(more), FormatError);
    for (const int delta : {-1, 1, 4}) {
      auto bad = good;
      const std::uint32_t n = static_cast<std::uint32_t>(static_cast<int>(events.size()) + delta);
      const std::uint32_t header = (n << 2) | (good[0] & 3u);
      for (int i = 0; i < 4; ++i) bad[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(header >> (8 * i));
      EXPECT_THROW((void)decode(bad), FormatError) << "count delta " << delta;
    }
  }
  // A count beyond what the format allows.
  std::vector<std::uint8_t> huge = {0xFC, 0xFF, 0xFF, 0xFF, 0, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_THROW((void)decode(huge), FormatError);
  // A time origin that does not fit a signed time.
  std::vector<std::uint8_t> neg = {0x04, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x80, 0x01};
  EXPECT_THROW((void)decode(neg), FormatError);
  // A masked x word whose mask reaches past x = 2047.
  std::vector<std::uint8_t> past = {0x08, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x02, 0x02, 0x00, 0xF0, 0xFF, 0x02};
  EXPECT_THROW((void)decode(past), FormatError);
  past[15] = 0xE0;  // x = 2047 alone, then a second word is missing
  EXPECT_THROW((void)decode(past), FormatError);
  // Seventeen delta nibbles.
  std::vector<std::uint8_t> longdelta = {0x04, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  longdelta.insert(longdelta.end(), 17, 0xF1);
  longdelta.push_back(0x01);
  EXPECT_THROW((void)decode(longdelta), FormatError);
}

// Corrupted buffers decode to exactly their header's count or throw; never anything else (ASan
// and UBSan builds check that no byte outside the buffer is read).
TEST(Ecf, CorruptedBuffersNeverMisbehave) {
  std::mt19937_64 rng(42);
  const auto events = dense_rows(4, 400);
  for (const EcfMode mode : kModes) {
    const auto good = ecf_encode(events, mode);
    for (int trial = 0; trial < 2000; ++trial) {
      auto bad = good;
      const int flips = 1 + static_cast<int>(rng() % 4);
      for (int f = 0; f < flips; ++f) bad[rng() % bad.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
      std::vector<Event> out;
      try {
        ecf_decode(bad, out, "", 0);
        EXPECT_EQ(out.size(), ecf_read_header(bad, "", 0).events);
        EXPECT_TRUE(is_time_sorted(out));
      } catch (const FormatError&) {
        EXPECT_TRUE(out.empty());
      }
    }
  }
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<std::uint8_t> noise(rng() % 64);
    for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
    std::vector<Event> out;
    try {
      ecf_decode(noise, out, "", 0);
    } catch (const FormatError&) {
    }
  }
}

}  // namespace
}  // namespace evlink::io
