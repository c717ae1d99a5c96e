#include "evlink/io/evt2.hpp"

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

using W = std::uint32_t;

constexpr W th(std::uint32_t v) { return 0x80000000u | v; }
constexpr W cd(unsigned p, unsigned ts, unsigned x, unsigned y) { return (p << 28) | (ts << 22) | (x << 11) | y; }
constexpr W trig(unsigned ts, unsigned id, unsigned v) { return 0xA0000000u | (ts << 22) | (id << 8) | v; }
constexpr W oth(unsigned s) { return 0xE0000000u | s; }
constexpr W cont(std::uint32_t v) { return 0xF0000000u | v; }
constexpr TimeUs kWrap = TimeUs{1} << 34;

using codec_testing::Decoded;

Decoded decode(std::span<const W> words, Geometry g = {640, 480}, bool shift = false, std::size_t chunk = 0,
               std::size_t out_size = 4096) {
  return codec_testing::decode_in_chunks(Evt2Decoder(g, shift), words, chunk, out_size);
}

std::vector<W> payload_words(const std::filesystem::path& path) { return codec_testing::payload_words<W>(path); }

std::vector<W> encode(EventSpan events, Geometry g = {640, 480}) {
  return codec_testing::encode_all(Evt2Encoder(g), events);
}

TEST(Evt2Decoder, TimeBaseAndLowBits) {
  const Decoded r = decode(std::vector<W>{cd(1, 5, 1, 1), th(100), cd(1, 5, 10, 20), cd(0, 63, 639, 479)});
  EXPECT_EQ(r.events, (std::vector<Event>{make_event(6405, 10, 20, 1), make_event(6463, 639, 479, 0)}));
  EXPECT_EQ(r.stats.words_before_time_base, 1u);
}

TEST(Evt2Decoder, WrapRule) {
  // Only a drop of (almost) the whole 34-bit range is a wrap.
  Decoded r = decode(std::vector<W>{th(0x0FFFFFFF), cd(0, 0, 0, 0), th(0), cd(0, 1, 0, 0), th(156), cd(0, 0, 0, 0)});
  ASSERT_EQ(r.events.size(), 3u);
  EXPECT_EQ(r.events[1].t, kWrap + 1);
  EXPECT_EQ(r.events[2].t, kWrap + 156 * 64);
  EXPECT_EQ(r.stats.time_wraps, 1u);
  // A drop that leaves more than 10 ms is time going backwards, kept and counted.
  r = decode(std::vector<W>{th(0x0FFFFFFF), cd(0, 0, 0, 0), th(200), cd(0, 0, 0, 0)});
  EXPECT_EQ(r.events.at(1).t, 200 * 64);
  EXPECT_EQ(r.stats.time_wraps, 0u);
  EXPECT_EQ(r.stats.time_backwards, 1u);
}

TEST(Evt2Decoder, TimeShiftTriggersOthersBounds) {
  Decoded r = decode(std::vector<W>{th(10), cd(1, 3, 0, 0), trig(4, 1, 1)}, {640, 480}, true);
  EXPECT_EQ(r.events.at(0).t, 3);
  EXPECT_EQ(r.triggers, (std::vector<TriggerEvent>{{4, 1, 1}}));
  r = decode(std::vector<W>{th(0), oth(0x0014), cont(0x7000000 | 21), oth(0x0016), cont(20), cont(1), 0x20000000u,
                            cd(0, 0, 640, 0), cd(0, 0, 0, 480), 0xD0000000u, cont(1), cont(2), cont(3), cont(4),
                            cont(5), cont(6)});
  EXPECT_EQ(r.stats.erc_in_count, 21u);  // 22-bit count
  EXPECT_EQ(r.stats.erc_out_count, 20u);
  EXPECT_EQ(r.stats.others_words, 10u);   // 2 OTHERS + 2 CONTINUED + IMU + 5 CONTINUED
  EXPECT_EQ(r.stats.reserved_words, 3u);  // orphan CONTINUED x2, type 0x2
  EXPECT_EQ(r.stats.out_of_bounds, 2u);
  EXPECT_TRUE(r.events.empty());
}

TEST(Evt2Decoder, OneEventPerWordFillsOutputExactly) {
  std::vector<W> words{th(0)};
  for (unsigned i = 0; i < 100; ++i) words.push_back(cd(0, 0, i, 0));
  Evt2Decoder d(Geometry{640, 480});
  std::vector<Event> out(40);
  std::size_t consumed = 0;
  EXPECT_EQ(d.decode(words, out, consumed, nullptr), 9u);  // stops below 32 free slots
  EXPECT_EQ(consumed, 10u);
}

struct Expected {
  codec_testing::ReferenceCounts counts;
  TimeUs t_first;
  TimeUs t_last;
  std::array<Event, 5> first;
};

class Evt2RealFile : public ::testing::TestWithParam<Expected> {};

TEST_P(Evt2RealFile, MatchesOpenEbReference) {
  const Expected& x = GetParam();
  EVLINK_REQUIRE_SHARED(path, std::string("prophesee/") + x.counts.file);
  const std::vector<W> words = payload_words(path);
  const Decoded r = decode(words);
  ASSERT_TRUE(codec_testing::matches_reference(r.events, r.stats, words.size(), x.counts));
  EXPECT_EQ(r.events.front().t, x.t_first);
  EXPECT_EQ(r.events.back().t, x.t_last);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(r.events[i], x.first[i]) << i;

  // SDK time shift subtracts the first TIME_HIGH << 6.
  const Decoded shifted = decode(words, {640, 480}, true);
  EXPECT_EQ(shifted.events.front().t, x.t_first - ((TimeUs{words[0] & 0x0FFFFFFF}) << 6));

  codec_testing::expect_same_in_random_pieces(
      [](std::span<const W> w, std::size_t chunk, std::size_t out) { return decode(w, {640, 480}, false, chunk, out); },
      std::span<const W>(words), r, 3);
  EXPECT_EQ(decode(encode(r.events)).events, r.events);
}

INSTANTIATE_TEST_SUITE_P(
    Prophesee, Evt2RealFile,
    ::testing::Values(
        Expected{{"faery_evt2.raw", 527244, 521252, 185861, 128979953, 216346680, 476298094656969},
                 913716224,
                 913812095,
                 {make_event(913716224, 35, 443, 1), make_event(913716224, 36, 443, 1),
                  make_event(913716224, 74, 443, 1), make_event(913716224, 75, 443, 1),
                  make_event(913716224, 72, 443, 1)}},
        Expected{{"expelliarmus_evt2_sample.raw", 542607, 539481, 367855, 171811022, 110162026, 724340275912},
                 1317888,
                 1367888,
                 {make_event(1317888, 237, 121, 1), make_event(1317888, 246, 121, 1),
                  make_event(1317888, 248, 132, 1), make_event(1317888, 239, 133, 1),
                  make_event(1317888, 256, 134, 1)}}));

TEST(Evt2Encoder, Words) {
  const std::vector<Event> ev{make_event(6405, 10, 20, 1), make_event(6463, 639, 479, 0), make_event(6464, 1, 2, 0)};
  EXPECT_EQ(encode(ev), (std::vector<W>{th(100), cd(1, 5, 10, 20), cd(0, 63, 639, 479), th(101), cd(0, 0, 1, 2)}));
  // Crossing a 2^34 wrap: TIME_HIGH(max), TIME_HIGH(0).
  const std::vector<Event> wrap{make_event(kWrap - 1, 0, 0, 0), make_event(kWrap + 64 * 5 + 1, 0, 0, 0)};
  EXPECT_EQ(encode(wrap), (std::vector<W>{th(0x0FFFFFFF), cd(0, 63, 0, 0), th(0), th(5), cd(0, 1, 0, 0)}));
}

TEST(Evt2Encoder, RoundTripsRandomStreamsAcrossThe34BitWrap) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    evlink::testing::StreamSpec spec;
    spec.seed = seed;
    spec.count = 60'000;
    spec.geometry = {640, 480};
    spec.t0 = kWrap - 2'000'000 + static_cast<TimeUs>(seed) * kWrap * (seed % 2);
    // Ordinary gaps, then gaps of up to two 34-bit wraps (about 18 wraps in all, t < 2^40).
    spec.p_gap = seed < 3 ? 0.003 : 0.0003;
    spec.max_gap_us = seed < 3 ? 40'000'000 : 2 * kWrap;
    const std::vector<Event> ev = evlink::testing::random_stream(spec);
    const Decoded r = decode(encode(ev), {640, 480}, false, 999, 77);
    ASSERT_EQ(r.events.size(), ev.size());
    EXPECT_TRUE(r.events == ev) << seed;
    EXPECT_EQ(r.stats.time_wraps, static_cast<std::uint64_t>(ev.back().t >> 34));
    EXPECT_EQ(r.stats.time_backwards, 0u);
  }
}

}  // namespace
}  // namespace evlink::io
