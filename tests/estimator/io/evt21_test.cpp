#include "evlink/io/evt21.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <span>
#include <vector>

#include "evlink/io/evt3.hpp"
#include "evlink/io/raw_header.hpp"
#include "raw_codec_testing.hpp"
#include "testing/generators.hpp"
#include "testing/shared_data.hpp"

namespace evlink::io {
namespace {

using W = std::uint64_t;
constexpr TimeUs kWrap = TimeUs{1} << 34;

// Logical word (bit 63 = MSB) from its two halves.
constexpr std::uint32_t th(std::uint32_t v) { return 0x80000000u | v; }
constexpr std::uint32_t cd(unsigned p, unsigned ts, unsigned x, unsigned y) {
  return (p << 28) | (ts << 22) | (x << 11) | y;
}

// The 64-bit little-endian value of the 8 bytes on disk.
W disk(Evt21Endianness e, std::uint32_t hi, std::uint32_t low) {
  return e == Evt21Endianness::kLegacy ? (W{low} << 32) | hi : (W{hi} << 32) | low;
}

using codec_testing::Decoded;

Decoded decode(std::span<const W> words, Evt21Endianness e, Geometry g = kEvk4Geometry, bool shift = false,
               std::size_t chunk = 0, std::size_t out_size = 4096) {
  return codec_testing::decode_in_chunks(Evt21Decoder(e, g, shift), words, chunk, out_size);
}

std::vector<W> encode(EventSpan events, Evt21Endianness e, Geometry g = kEvk4Geometry) {
  return codec_testing::encode_all(Evt21Encoder(e, g), events);
}

constexpr Evt21Endianness kBoth[] = {Evt21Endianness::kLegacy, Evt21Endianness::kLittle};

TEST(Evt21, LegacyByteOrderIsHighHalfFirst) {
  // Docs: the logical word 0x0102030405060708 is sent as bytes 04 03 02 01 08 07 06 05.
  const W v = disk(Evt21Endianness::kLegacy, 0x01020304u, 0x05060708u);
  unsigned char bytes[8];
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<unsigned char>(v >> (8 * i));  // little-endian store
  EXPECT_EQ(bytes[0], 0x04);
  EXPECT_EQ(bytes[3], 0x01);
  EXPECT_EQ(bytes[4], 0x08);
  EXPECT_EQ(bytes[7], 0x05);
}

TEST(Evt21Decoder, VectorsTimeAndBounds) {
  for (const auto e : kBoth) {
    const std::vector<W> words{disk(e, cd(1, 0, 0, 0), 1),  // before the time base
                               disk(e, th(100), 0),
                               disk(e, cd(1, 5, 32, 7), 0x80000005u),
                               disk(e, cd(0, 6, 1248, 700), 0xC0000001u),  // x 1278, 1279 in bounds
                               disk(e, cd(0, 6, 1264, 700), 0x00030001u),  // x 1280, 1281 out
                               disk(e, cd(0, 6, 0, 720), 1)};
    const Decoded r = decode(words, e);
    const std::vector<Event> expected{make_event(6405, 32, 7, 1),    make_event(6405, 34, 7, 1),
                                      make_event(6405, 63, 7, 1),    make_event(6406, 1248, 700, 0),
                                      make_event(6406, 1278, 700, 0), make_event(6406, 1279, 700, 0),
                                      make_event(6406, 1264, 700, 0)};
    EXPECT_EQ(r.events, expected);
    EXPECT_EQ(r.stats.words_before_time_base, 1u);
    EXPECT_EQ(r.stats.out_of_bounds, 3u);
  }
}

TEST(Evt21Decoder, OnlyAFullDropIsAWrap) {
  for (const auto e : kBoth) {
    Decoded r = decode(std::vector<W>{disk(e, th(0x0FFFFFFF), 0), disk(e, th(0), 0), disk(e, cd(0, 1, 0, 0), 1)}, e);
    EXPECT_EQ(r.events.at(0).t, kWrap + 1);
    EXPECT_EQ(r.stats.time_wraps, 1u);
    r = decode(std::vector<W>{disk(e, th(0x0FFFFFFF), 0), disk(e, cd(0, 0, 0, 0), 1), disk(e, th(1), 0),
                              disk(e, cd(0, 0, 0, 0), 1)},
               e);
    EXPECT_EQ(r.events.at(1).t, 64);
    EXPECT_EQ(r.stats.time_wraps, 0u);
    EXPECT_EQ(r.stats.time_backwards, 1u);
  }
}

TEST(Evt21Decoder, TriggersOthersShift) {
  const auto e = Evt21Endianness::kLegacy;
  const Decoded r = decode(std::vector<W>{disk(e, th(2), 0), disk(e, 0xA0000000u | (7u << 22) | (3u << 8) | 1u, 0),
                                          disk(e, 0xE0000000u | 0x0014u, 0xFFC00000u | 42u),
                                          disk(e, 0xE0000000u | 0x0016u, 40u), disk(e, 0xF0000000u, 0),
                                          disk(e, 0x30000000u, 0)},
                           e, kEvk4Geometry, true);
  EXPECT_EQ(r.triggers, (std::vector<TriggerEvent>{{7, 1, 3}}));
  EXPECT_EQ(r.stats.erc_in_count, 42u);
  EXPECT_EQ(r.stats.erc_out_count, 40u);
  EXPECT_EQ(r.stats.others_words, 3u);
  EXPECT_EQ(r.stats.reserved_words, 1u);
  EXPECT_EQ(r.stats.time_wraps, 0u);
}

TEST(Evt21Encoder, GroupsRunsIntoOneWord) {
  std::vector<Event> ev;
  for (std::uint16_t x = 64; x < 96; x += 2) ev.push_back(make_event(70, x, 9, 1));
  ev.push_back(make_event(70, 96, 9, 1));
  const std::vector<W> words = encode(ev, Evt21Endianness::kLegacy);
  EXPECT_EQ(words, (std::vector<W>{disk(Evt21Endianness::kLegacy, th(1), 0),
                                   disk(Evt21Endianness::kLegacy, cd(1, 6, 64, 9), 0x55555555u),
                                   disk(Evt21Endianness::kLegacy, cd(1, 6, 96, 9), 1u)}));
}

TEST(Evt21Encoder, RoundTripsRandomStreams) {
  for (const auto e : kBoth) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      evlink::testing::StreamSpec spec;
      spec.seed = seed;
      spec.count = 50'000;
      spec.p_run = 0.4;
      spec.t0 = seed == 1 ? 0 : kWrap - 3'000'000;
      spec.p_gap = seed == 3 ? 0.0003 : 0.003;
      spec.max_gap_us = seed == 3 ? 2 * kWrap : 40'000'000;
      const std::vector<Event> ev = evlink::testing::random_stream(spec);
      const std::vector<W> words = encode(ev, e);
      EXPECT_LT(words.size(), ev.size());
      const Decoded r = decode(words, e, kEvk4Geometry, false, 777, 32);
      ASSERT_EQ(r.events.size(), ev.size());
      EXPECT_TRUE(r.events == ev) << seed;
      EXPECT_EQ(r.stats.time_wraps, static_cast<std::uint64_t>(ev.back().t >> 34));
    }
  }
}

TEST(Evt21Encoder, RealVectorizedSampleRoundTrips) {
  EVLINK_REQUIRE_SHARED(path, "prophesee/expelliarmus_evt3_sample.raw");
  const std::vector<std::uint16_t> words = codec_testing::payload_words<std::uint16_t>(path);
  Evt3Decoder d3(kEvk4Geometry);
  std::vector<Event> ev(300'000);
  std::size_t consumed = 0;
  ev.resize(d3.decode(words, ev, consumed, nullptr));
  ASSERT_EQ(ev.size(), 219'596u);
  for (const auto e : kBoth) EXPECT_EQ(decode(encode(ev, e), e).events, ev);
}

}  // namespace
}  // namespace evlink::io
