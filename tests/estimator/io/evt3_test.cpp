#include "evlink/io/evt3.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "evlink/io/raw_header.hpp"
#include "raw_codec_testing.hpp"
#include "testing/generators.hpp"
#include "testing/shared_data.hpp"

namespace evlink::io {
namespace {

using W = std::uint16_t;

constexpr W th(unsigned v) { return static_cast<W>(0x8000 | v); }
constexpr W tl(unsigned v) { return static_cast<W>(0x6000 | v); }
constexpr W ay(unsigned y) { return static_cast<W>(0x0000 | y); }
constexpr W ax(unsigned x, unsigned p = 0) { return static_cast<W>(0x2000 | (p << 11) | x); }
constexpr W vb(unsigned x, unsigned p = 0) { return static_cast<W>(0x3000 | (p << 11) | x); }
constexpr W v12(unsigned m) { return static_cast<W>(0x4000 | m); }
constexpr W v8(unsigned m) { return static_cast<W>(0x5000 | m); }
constexpr W trig(unsigned id, unsigned v) { return static_cast<W>(0xA000 | (id << 8) | v); }
constexpr W oth(unsigned s) { return static_cast<W>(0xE000 | s); }
constexpr W c12(unsigned v) { return static_cast<W>(0xF000 | v); }
constexpr W c4(unsigned v) { return static_cast<W>(0x7000 | v); }

using codec_testing::Decoded;

// Decodes `words` handed over `chunk` words at a time into an output span of `out_size`.
Decoded decode(std::span<const W> words, Geometry g = kEvk4Geometry, bool shift = false, std::size_t chunk = 0,
               std::size_t out_size = 4096) {
  return codec_testing::decode_in_chunks(Evt3Decoder(g, shift), words, chunk, out_size);
}

std::vector<W> payload_words(const std::filesystem::path& path) { return codec_testing::payload_words<W>(path); }

std::vector<W> encode(EventSpan events, Geometry g = kEvk4Geometry) {
  return codec_testing::encode_all(Evt3Encoder(g), events);
}

std::array<std::uint64_t, 16> histogram(std::span<const W> words) {
  std::array<std::uint64_t, 16> h{};
  for (const W w : words) ++h[w >> 12];
  return h;
}

// ----------------------------------------------------------------------------- decoder units

TEST(Evt3Decoder, SkipsWordsBeforeFirstTimeHigh) {
  const std::vector<W> words{ay(5), ax(1, 1), tl(3), th(1), ay(2), ax(3)};
  const Decoded r = decode(words);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0], make_event(1 << 12, 3, 2, 0));
  EXPECT_EQ(r.stats.words_before_time_base, 3u);
  EXPECT_EQ(r.stats.words, words.size());
}

TEST(Evt3Decoder, DecreasingTimeLowIsNotAWrap) {
  // Real IMX636 pair (0x632B, 0x6320): 811 then 800 within one TIME_HIGH.
  const Decoded r = decode(std::vector<W>{th(0xB2D), tl(0x32B), tl(0x320), ay(1), ax(2, 1)});
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].t, (0xB2D << 12) | 0x320);
  EXPECT_EQ(r.stats.time_wraps, 0u);
  EXPECT_EQ(r.stats.time_backwards, 0u);  // no event was emitted at 811
}

TEST(Evt3Decoder, TimeHighSemantics) {
  // Backward step smaller than half the range: kept (and counted), not a wrap.
  Decoded r = decode(std::vector<W>{th(2), ay(0), ax(0), th(1), ax(1)});
  ASSERT_EQ(r.events.size(), 2u);
  EXPECT_EQ(r.events[1].t, 1 << 12);
  EXPECT_EQ(r.stats.time_backwards, 1u);
  EXPECT_EQ(r.stats.time_wraps, 0u);
  // Drop from 0xFFD to 1: a wrap, t = 0x1001 << 12.
  r = decode(std::vector<W>{th(0xFFD), ay(0), ax(0), th(1), ax(1)});
  ASSERT_EQ(r.events.size(), 2u);
  EXPECT_EQ(r.events[1].t, TimeUs{0x1001} << 12);
  EXPECT_EQ(r.stats.time_wraps, 1u);
  // A TIME_HIGH change resets the low part; a repeated TIME_HIGH does not.
  r = decode(std::vector<W>{th(1), tl(5), ay(0), ax(0), th(2), ax(1), tl(7), th(2), ax(2)});
  ASSERT_EQ(r.events.size(), 3u);
  EXPECT_EQ(r.events[0].t, (1 << 12) | 5);
  EXPECT_EQ(r.events[1].t, 2 << 12);
  EXPECT_EQ(r.events[2].t, (2 << 12) | 7);
}

TEST(Evt3Decoder, TimeShift) {
  Decoded r = decode(std::vector<W>{th(5), tl(1), ay(0), ax(0)}, kEvk4Geometry, true);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].t, 4096 + 1);
  r = decode(std::vector<W>{th(0), tl(9), ay(0), ax(0)}, kEvk4Geometry, true);
  EXPECT_EQ(r.events.at(0).t, 9);
}

TEST(Evt3Decoder, Vectors) {
  const Decoded r = decode(std::vector<W>{th(0), ay(10), vb(64, 1), v12(0x801), v12(0x001), v8(0x80)});
  const std::vector<Event> expected{make_event(0, 64, 10, 1), make_event(0, 75, 10, 1), make_event(0, 76, 10, 1),
                                    make_event(0, 95, 10, 1)};
  EXPECT_EQ(r.events, expected);
  // A lone VECT_8 after a base is decoded (as OpenEB's standalone decoder does).
  EXPECT_EQ(decode(std::vector<W>{th(0), ay(0), vb(32), v8(0x3)}).events,
            (std::vector<Event>{make_event(0, 32, 0, 0), make_event(0, 33, 0, 0)}));
  // Vector words without any VECT_BASE_X: ignored and counted.
  const Decoded orphan = decode(std::vector<W>{th(0), ay(0), v12(0xFFF), v8(0xFF)});
  EXPECT_TRUE(orphan.events.empty());
  EXPECT_EQ(orphan.stats.orphan_vectors, 2u);
}

TEST(Evt3Decoder, OthersAndErcCounters) {
  const Decoded r = decode(std::vector<W>{th(0), oth(0x014), c12(0x123), c12(0x456), c4(0x7), oth(0x016), c12(1),
                                          c12(0), c4(0), oth(0x0FF), ay(0), c12(5), c4(1)});
  EXPECT_EQ(r.stats.erc_in_count, 0x7456123u);
  EXPECT_EQ(r.stats.erc_out_count, 1u);
  EXPECT_EQ(r.stats.others_words, 9u);
  EXPECT_EQ(r.stats.reserved_words, 2u);  // CONTINUED words that follow no OTHERS
}

TEST(Evt3Decoder, OutOfBoundsAndReserved) {
  const Decoded r = decode(std::vector<W>{th(0), ax(7), ay(720), ax(5), ay(0x800 | 5), ax(5), ay(5), ax(1280),
                                          ax(1279), 0x9999, 0xB000, 0xC000, 0xD000, 0x1000, vb(1270), v12(0xFFF)});
  std::vector<Event> expected{make_event(0, 1279, 5, 0)};
  for (std::uint16_t x = 1270; x < 1280; ++x) expected.push_back(make_event(0, x, 5, 0));
  EXPECT_EQ(r.events, expected);
  // before any ADDR_Y, y = 720, master/slave bit 11, x = 1280, and x = 1280, 1281 of the vector
  EXPECT_EQ(r.stats.out_of_bounds, 6u);
  EXPECT_EQ(r.stats.reserved_words, 5u);
  // Unknown geometry: only the 11-bit fields limit, and bit 11 of ADDR_Y still drops.
  const Decoded any = decode(std::vector<W>{th(0), ay(2000), ax(2047), ay(0x800), ax(1)}, Geometry{});
  EXPECT_EQ(any.events, (std::vector<Event>{make_event(0, 2047, 2000, 0)}));
}

TEST(Evt3Decoder, Triggers) {
  const Decoded r = decode(std::vector<W>{th(3), tl(0x10), trig(1, 1), tl(0x11), trig(0, 0)});
  EXPECT_EQ(r.triggers, (std::vector<TriggerEvent>{{(3 << 12) | 0x10, 1, 1}, {(3 << 12) | 0x11, 0, 0}}));
}

TEST(Evt3Decoder, StopsWhenOutputIsNearlyFull) {
  std::vector<W> words{th(0), ay(0)};
  for (unsigned x = 0; x < 200; ++x) words.push_back(ax(x));
  Evt3Decoder d(kEvk4Geometry);
  std::vector<Event> out(40);
  std::size_t consumed = 0;
  const std::size_t n = d.decode(words, out, consumed, nullptr);
  EXPECT_LT(out.size() - n, Evt3Decoder::kMinOutputSpace);
  EXPECT_EQ(consumed, n + 2);
  std::vector<Event> tiny(Evt3Decoder::kMinOutputSpace - 1);
  EXPECT_EQ(d.decode(std::span(words).subspan(consumed), tiny, consumed, nullptr), 0u);
  EXPECT_EQ(consumed, 0u);
}

// ----------------------------------------------------------------------------- real data

struct Expected {
  codec_testing::ReferenceCounts counts;
  std::array<Event, 5> first;
  std::array<Event, 5> last;
  TimeUs first_t_shifted;
};

class Evt3RealFile : public ::testing::TestWithParam<Expected> {};

TEST_P(Evt3RealFile, MatchesOpenEbReference) {
  const Expected& x = GetParam();
  EVLINK_REQUIRE_SHARED(path, std::string("prophesee/") + x.counts.file);
  const std::vector<W> words = payload_words(path);
  const Decoded r = decode(words);
  ASSERT_TRUE(codec_testing::matches_reference(r.events, r.stats, words.size(), x.counts));
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(r.events[i], x.first[i]) << i;
    EXPECT_EQ(r.events[r.events.size() - 5 + i], x.last[i]) << i;
  }
  // A correct camera file: nothing recovered but the OTHERS words.
  EXPECT_EQ(r.stats.orphan_vectors, 0u);
  EXPECT_EQ(r.stats.time_wraps, 0u);

  // Metavision's default time shift.
  const Decoded shifted = decode(words, kEvk4Geometry, true);
  ASSERT_EQ(shifted.events.size(), x.counts.events);
  EXPECT_EQ(shifted.events.front().t, x.first_t_shifted);
  EXPECT_EQ(r.events.front().t - shifted.events.front().t, r.events.back().t - shifted.events.back().t);

  // Buffer boundaries anywhere, output spans of any size >= kMinOutputSpace: same result.
  codec_testing::expect_same_in_random_pieces(
      [](std::span<const W> w, std::size_t chunk, std::size_t out) {
        return decode(w, kEvk4Geometry, false, chunk, out);
      },
      std::span<const W>(words), r, 7);

  // Re-encoding reproduces the events exactly.
  const std::vector<W> again = encode(r.events);
  EXPECT_EQ(decode(again).events, r.events);
}

INSTANTIATE_TEST_SUITE_P(
    Prophesee, Evt3RealFile,
    ::testing::Values(
        Expected{{"expelliarmus_evt3_sample.raw", 308943, 219596, 115532, 159113225, 85638051, 2574324900467},
                 {make_event(11718656, 874, 200, 0), make_event(11718656, 806, 200, 1),
                  make_event(11718656, 882, 201, 0), make_event(11718656, 1085, 201, 1),
                  make_event(11718656, 1235, 201, 1)},
                 {make_event(11727457, 1249, 573, 0), make_event(11727457, 549, 573, 1),
                  make_event(11727457, 170, 572, 0), make_event(11727457, 1249, 572, 0),
                  make_event(11727457, 1218, 572, 1)},
                 4096},
        Expected{{"ecc_evt3_trigger.raw", 379148, 82469, 41439, 42078718, 31656267, 1222326831810},
                 {make_event(14224870, 354, 604, 1), make_event(14224883, 835, 577, 1),
                  make_event(14224884, 54, 188, 0), make_event(14224890, 67, 110, 0),
                  make_event(14224895, 732, 333, 0)},
                 {make_event(15476142, 1157, 361, 0), make_event(15476146, 11, 299, 0),
                  make_event(15476169, 1086, 438, 1), make_event(15476176, 1188, 344, 1),
                  make_event(15476187, 15, 157, 0)},
                 7654}));

TEST(Evt3RealFile, EccTriggersAndMonitoring) {
  EVLINK_REQUIRE_SHARED(path, "prophesee/ecc_evt3_trigger.raw");
  const Decoded r = decode(payload_words(path));
  EXPECT_EQ(r.triggers, (std::vector<TriggerEvent>{{14547491, 0, 0}, {14549491, 1, 0}}));
  // 15688 OTHERS + 25024 CONTINUED_12 + 12512 CONTINUED_4; counters summed independently.
  EXPECT_EQ(r.stats.others_words, 53224u);
  EXPECT_EQ(r.stats.erc_in_count, 82460u);
  EXPECT_EQ(r.stats.erc_out_count, 82460u);
}

TEST(Evt3RealFile, VectorizedSampleReencodesWithVectors) {
  EVLINK_REQUIRE_SHARED(path, "prophesee/expelliarmus_evt3_sample.raw");
  const Decoded r = decode(payload_words(path));
  const std::vector<W> again = encode(r.events);
  const auto h = histogram(again);
  EXPECT_GT(h[evt3::kVect12], 0u);
  EXPECT_EQ(h[evt3::kVect12], 2 * h[evt3::kVect8]);  // always whole 12/12/8 triples
  EXPECT_LE(h[evt3::kVectBaseX], h[evt3::kVect8]);
  EXPECT_LT(h[evt3::kAddrX], r.events.size());
}

// ----------------------------------------------------------------------------- encoder

TEST(Evt3Encoder, WordsForSimpleEvents) {
  const std::vector<Event> ev{make_event(0x123456, 5, 7, 1), make_event(0x123456, 9, 7, 0),
                              make_event(0x123457, 9, 8, 0)};
  EXPECT_EQ(encode(ev), (std::vector<W>{th(0x123), tl(0x456), ay(7), ax(5, 1), ax(9, 0), tl(0x457), ay(8), ax(9)}));
}

TEST(Evt3Encoder, VectorisesRunsLikeTheSensor) {
  std::vector<Event> ev;
  for (std::uint16_t x = 64; x < 128; ++x) ev.push_back(make_event(10, x, 3, 1));
  ev.push_back(make_event(10, 200, 3, 1));
  // Two full blocks: the second continues from the base the first one left (base_x += 32).
  EXPECT_EQ(encode(ev), (std::vector<W>{th(0), tl(10), ay(3), vb(64, 1), v12(0xFFF), v12(0xFFF), v8(0xFF),
                                        v12(0xFFF), v12(0xFFF), v8(0xFF), ax(200, 1)}));
  // Four events are cheaper as ADDR_X than as a 4-word vector.
  ev.assign({make_event(0, 1, 0, 0), make_event(0, 3, 0, 0), make_event(0, 5, 0, 0), make_event(0, 7, 0, 0)});
  EXPECT_EQ(encode(ev), (std::vector<W>{th(0), ay(0), ax(1), ax(3), ax(5), ax(7)}));
  // Not in increasing x: order is kept, so no vector.
  ev.clear();
  for (std::uint16_t x = 10; x > 0; --x) ev.push_back(make_event(0, x, 0, 0));
  EXPECT_EQ(histogram(encode(ev))[evt3::kAddrX], 10u);
  // A block that would cross the right border is never vectorised (OpenEB skips such vectors).
  ev.clear();
  for (std::uint16_t x = 620; x < 630; ++x) ev.push_back(make_event(0, x, 0, 0));
  const Geometry odd{630, 10};
  EXPECT_EQ(histogram(encode(ev, odd))[evt3::kAddrX], 10u);
  EXPECT_EQ(decode(encode(ev, odd), odd).events, ev);
}

TEST(Evt3Encoder, RoundTripsRandomStreamsAcrossManyWraps) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    evlink::testing::StreamSpec spec;
    spec.seed = seed;
    spec.count = 60'000;
    spec.p_run = 0.3;
    spec.p_gap = 0.003;
    spec.max_gap_us = 40'000'000;                           // several 16.7 s wraps per gap
    spec.t0 = seed % 2 == 0 ? 0 : (TimeUs{1} << 34) - 1'000;  // a first time far beyond 2^24
    const std::vector<Event> ev = evlink::testing::random_stream(spec);
    const std::vector<W> words = encode(ev);
    const Decoded r = decode(words, kEvk4Geometry, false, 1000, 100);
    ASSERT_EQ(r.events.size(), ev.size());
    EXPECT_TRUE(r.events == ev) << seed;
    EXPECT_EQ(r.stats.time_wraps, static_cast<std::uint64_t>(ev.back().t >> 24));
    EXPECT_EQ(r.stats.time_backwards, 0u);
    EXPECT_EQ(r.stats.out_of_bounds, 0u);
    const auto h = histogram(words);
    EXPECT_GT(h[evt3::kVect12], 0u);
    EXPECT_LT(h[evt3::kAddrX], ev.size());
  }
}

}  // namespace
}  // namespace evlink::io
