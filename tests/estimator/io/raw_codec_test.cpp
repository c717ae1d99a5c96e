// Properties every RAW codec (EVT 2.0, EVT 2.1 in both byte orders, EVT 3.0) has, as typed tests:
// the input checks and errors the encoders share (detail::RawEncoderBase), the time-base
// bookkeeping the decoders share (detail::RawDecoderBase), streaming round trips with triggers,
// and decoding arbitrary words. What depends on a format's bit layout stays in its own test.
#include "evlink/io/detail/raw_codec.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/io/evt2.hpp"
#include "evlink/io/evt21.hpp"
#include "evlink/io/evt3.hpp"
#include "raw_codec_testing.hpp"
#include "testing/generators.hpp"

namespace evlink::io {
namespace {

using codec_testing::Decoded;
using codec_testing::decode_in_chunks;

// One codec per type: how to make its encoder and decoder, where its type nibble sits, and the
// period of its sensor clock.
struct Evt2Codec {
  using Encoder = Evt2Encoder;
  using Decoder = Evt2Decoder;
  static constexpr TimeUs kClockPeriodUs = TimeUs{1} << 34;
  static Encoder encoder(Geometry g, std::string file = {}) { return Encoder(g, std::move(file)); }
  static Decoder decoder(Geometry g, bool shift = false) { return Decoder(g, shift); }
  static unsigned type(Encoder::Word w) { return w >> 28; }
  static constexpr unsigned kTimeHigh = evt2::kTimeHigh;
};

template <Evt21Endianness kOrder>
struct Evt21Codec {
  using Encoder = Evt21Encoder;
  using Decoder = Evt21Decoder;
  static constexpr TimeUs kClockPeriodUs = TimeUs{1} << 34;
  static Encoder encoder(Geometry g, std::string file = {}) { return Encoder(kOrder, g, std::move(file)); }
  static Decoder decoder(Geometry g, bool shift = false) { return Decoder(kOrder, g, shift); }
  // The half holding the type is the low one in legacy order, the high one in little-endian order.
  static unsigned type(Encoder::Word w) {
    return static_cast<unsigned>((kOrder == Evt21Endianness::kLegacy ? w : w >> 32) >> 28) & 0xFu;
  }
  static constexpr unsigned kTimeHigh = evt21::kTimeHigh;
};

struct Evt3Codec {
  using Encoder = Evt3Encoder;
  using Decoder = Evt3Decoder;
  static constexpr TimeUs kClockPeriodUs = TimeUs{1} << 24;
  static Encoder encoder(Geometry g, std::string file = {}) { return Encoder(g, std::move(file)); }
  static Decoder decoder(Geometry g, bool shift = false) { return Decoder(g, shift); }
  static unsigned type(Encoder::Word w) { return static_cast<unsigned>(w >> 12); }
  static constexpr unsigned kTimeHigh = evt3::kTimeHigh;
};

template <class Codec>
class RawCodec : public ::testing::Test {
 protected:
  using Word = typename Codec::Encoder::Word;
  static constexpr int kMaxTriggerId = Codec::Encoder::kMaxTriggerId;

  static std::vector<Word> encode(EventSpan events, Geometry g = kEvk4Geometry) {
    return codec_testing::encode_all(Codec::encoder(g), events);
  }
  static Decoded decode(std::span<const Word> words, Geometry g = kEvk4Geometry, std::size_t chunk = 0,
                        std::size_t out_size = 4096) {
    return decode_in_chunks(Codec::decoder(g), words, chunk, out_size);
  }
  static std::vector<Word> words_of(typename Codec::Encoder& enc) {
    enc.finish();
    return {enc.words().begin(), enc.words().end()};
  }
};

using Codecs = ::testing::Types<Evt2Codec, Evt21Codec<Evt21Endianness::kLegacy>,
                                Evt21Codec<Evt21Endianness::kLittle>, Evt3Codec>;
TYPED_TEST_SUITE(RawCodec, Codecs);

// ----------------------------------------------------------------------------- encoder checks

TYPED_TEST(RawCodec, EncoderNeedsAKnownGeometryOfAtMost2048) {
  EXPECT_THROW(TypeParam::encoder(Geometry{}), Error);
  EXPECT_THROW(TypeParam::encoder(Geometry{4096, 10}), Error);
  EXPECT_THROW(TypeParam::encoder(Geometry{10, 2049}), Error);
  EXPECT_NO_THROW(TypeParam::encoder(Geometry{2048, 2048}));
}

TYPED_TEST(RawCodec, EncoderRejectsEventsOutsideTheGeometry) {
  for (const Event& bad : {make_event(0, 1280, 0, 0), make_event(0, 0, 720, 0)}) {
    auto enc = TypeParam::encoder(kEvk4Geometry, "out.raw");
    try {
      enc.encode(std::vector<Event>{make_event(0, 1279, 719, 1), bad});
      FAIL() << "no error";
    } catch (const FormatError& e) {
      EXPECT_EQ(e.file(), "out.raw");
      EXPECT_EQ(e.offset(), 1u);
      EXPECT_NE(std::string(e.what()).find("outside the 1280x720 geometry"), std::string::npos) << e.what();
    }
  }
}

TYPED_TEST(RawCodec, EncoderRejectsTimeGoingBackwardsAndKeepsTheEventsBefore) {
  auto enc = TypeParam::encoder(kEvk4Geometry, "out.raw");
  enc.encode(std::vector<Event>{make_event(10, 0, 0, 0), make_event(10, 5, 0, 0)});
  try {
    enc.encode(std::vector<Event>{make_event(11, 1, 0, 0), make_event(9, 2, 0, 0)});
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.file(), "out.raw");
    EXPECT_EQ(e.offset(), 3u);  // index in the whole stream, not in the call
    EXPECT_NE(std::string(e.what()).find("earlier than the previous 11 us"), std::string::npos) << e.what();
  }
  const std::vector<Event> before{make_event(10, 0, 0, 0), make_event(10, 5, 0, 0), make_event(11, 1, 0, 0)};
  EXPECT_EQ(this->decode(this->words_of(enc)).events, before);
}

TYPED_TEST(RawCodec, EncoderTakesExactlyTheTimeRange) {
  for (const TimeUs t : {TimeUs{-1}, kMaxRawEncodeTimeUs}) {
    EXPECT_THROW(TypeParam::encoder(kEvk4Geometry).encode(std::vector<Event>{make_event(t, 0, 0, 0)}), FormatError)
        << t;
  }
  // Both ends of [0, 2^40) survive, reached from 0 or directly.
  const std::vector<Event> ends{make_event(0, 1, 2, 1), make_event(kMaxRawEncodeTimeUs - 1, 3, 4, 0)};
  EXPECT_EQ(this->decode(this->encode(ends)).events, ends);
  const std::vector<Event> last{make_event(kMaxRawEncodeTimeUs - 1, 3, 4, 0)};
  EXPECT_EQ(this->decode(this->encode(last)).events, last);
}

TYPED_TEST(RawCodec, EncoderRejectsBadTriggers) {
  const int max_id = TestFixture::kMaxTriggerId;
  for (const int id : {-1, max_id + 1}) {
    EXPECT_THROW(TypeParam::encoder(kEvk4Geometry).encode_trigger(TriggerEvent{0, 0, static_cast<std::int16_t>(id)}),
                 FormatError)
        << id;
  }
  EXPECT_THROW(TypeParam::encoder(kEvk4Geometry).encode_trigger(TriggerEvent{-1, 0, 0}), FormatError);
  EXPECT_THROW(TypeParam::encoder(kEvk4Geometry).encode_trigger(TriggerEvent{kMaxRawEncodeTimeUs, 0, 0}),
               FormatError);
  auto enc = TypeParam::encoder(kEvk4Geometry, "out.raw");
  enc.encode(std::vector<Event>{make_event(100, 0, 0, 0)});
  enc.encode_trigger(TriggerEvent{100, 1, static_cast<std::int16_t>(max_id)});
  try {
    enc.encode_trigger(TriggerEvent{99, 0, 0});
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.file(), "out.raw");
    EXPECT_EQ(e.offset(), 1u);  // the trigger's index
  }
  const Decoded r = this->decode(this->words_of(enc));
  EXPECT_EQ(r.triggers, (std::vector<TriggerEvent>{{100, 1, static_cast<std::int16_t>(max_id)}}));
}

// ----------------------------------------------------------------------------- round trips

TYPED_TEST(RawCodec, StreamsAcrossCallsWithTriggersAndClockWraps) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    evlink::testing::StreamSpec spec;
    spec.seed = seed;
    spec.count = 20'000;
    spec.p_run = 0.4;
    spec.t0 = TypeParam::kClockPeriodUs * static_cast<TimeUs>(seed) - 50'000;
    spec.p_gap = 0.002;
    spec.max_gap_us = 2 * TypeParam::kClockPeriodUs;
    const std::vector<Event> ev = evlink::testing::random_stream(spec);
    auto enc = TypeParam::encoder(kEvk4Geometry);
    std::vector<typename TestFixture::Word> words;
    std::vector<TriggerEvent> triggers;
    // Uneven slices (vector groups span calls), a trigger after each, words taken now and then.
    for (std::size_t i = 0, n = 1; i < ev.size(); i += n, n = n * 3 % 97 + 1) {
      const std::size_t len = std::min(n, ev.size() - i);
      enc.encode(EventSpan(ev).subspan(i, len));
      const TriggerEvent tr{ev[i + len - 1].t, static_cast<std::int16_t>(i % 2),
                            static_cast<std::int16_t>(i % (TestFixture::kMaxTriggerId + 1))};
      enc.encode_trigger(tr);
      triggers.push_back(tr);
      if (i % 3 == 0) {
        words.insert(words.end(), enc.words().begin(), enc.words().end());
        enc.clear_words();
      }
    }
    enc.finish();
    words.insert(words.end(), enc.words().begin(), enc.words().end());
    EXPECT_EQ(enc.events_encoded(), ev.size());
    const Decoded r = this->decode(words, kEvk4Geometry, 555, 40);
    EXPECT_TRUE(r.events == ev) << seed;
    EXPECT_EQ(r.triggers, triggers);
    EXPECT_EQ(r.stats.words, words.size());
    EXPECT_EQ(r.stats.time_wraps, static_cast<std::uint64_t>(ev.back().t / TypeParam::kClockPeriodUs));
    EXPECT_EQ(r.stats.time_backwards, 0u);
    EXPECT_EQ(r.stats.out_of_bounds, 0u);
    EXPECT_EQ(r.stats.reserved_words, 0u);
  }
}

// ----------------------------------------------------------------------------- any words

TYPED_TEST(RawCodec, WordsBeforeTheFirstTimeHighAreSkippedAndCounted) {
  std::mt19937_64 rng(11);
  std::vector<typename TestFixture::Word> words(500);
  for (auto& w : words) {
    do {
      w = static_cast<typename TestFixture::Word>(rng());
    } while (TypeParam::type(w) == TypeParam::kTimeHigh);
  }
  auto d = TypeParam::decoder(kEvk4Geometry);
  std::vector<Event> out(64);
  std::size_t consumed = 0;
  EXPECT_EQ(d.decode(words, out, consumed, nullptr), 0u);
  EXPECT_EQ(consumed, words.size());
  EXPECT_FALSE(d.has_time_base());
  EXPECT_EQ(d.stats().words_before_time_base, words.size());
  EXPECT_EQ(d.stats().words, words.size());
  // The first TIME_HIGH starts the time base; the words after it count as decoded.
  const std::vector<Event> one{make_event(200, 7, 8, 1)};
  const std::vector<typename TestFixture::Word> tail = this->encode(one);
  ASSERT_EQ(TypeParam::type(tail.front()), TypeParam::kTimeHigh);
  EXPECT_EQ(d.decode(tail, out, consumed, nullptr), 1u);
  EXPECT_EQ(out[0], one[0]);
  EXPECT_TRUE(d.has_time_base());
  EXPECT_EQ(d.time_shift_us(), 0);
  EXPECT_EQ(d.stats().words_before_time_base, words.size());
  EXPECT_EQ(d.stats().words, words.size() + tail.size());
}

TYPED_TEST(RawCodec, RandomWordsDecodeTheSameInAnyPieces) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 rng(seed);
    std::vector<typename TestFixture::Word> words(3000);
    for (auto& w : words) w = static_cast<typename TestFixture::Word>(rng());
    const Geometry g = seed % 2 == 0 ? Geometry{} : kEvk4Geometry;
    const Decoded whole = this->decode(words, g);
    EXPECT_EQ(whole.stats.words, words.size());
    for (const Event& e : whole.events) {
      ASSERT_TRUE(e.x < (g.known() ? g.width : 2048) && e.y < (g.known() ? g.height : 2048)) << e.x << "," << e.y;
    }
    const std::size_t chunk = std::uniform_int_distribution<std::size_t>(1, 200)(rng);
    const std::size_t out = std::uniform_int_distribution<std::size_t>(32, 100)(rng);
    const Decoded pieces = this->decode(words, g, chunk, out);
    EXPECT_EQ(pieces.events, whole.events) << seed << " " << chunk << " " << out;
    EXPECT_EQ(pieces.triggers, whole.triggers) << seed;
    EXPECT_EQ(pieces.stats.out_of_bounds, whole.stats.out_of_bounds) << seed;
    EXPECT_EQ(pieces.stats.reserved_words, whole.stats.reserved_words) << seed;
    EXPECT_EQ(pieces.stats.others_words, whole.stats.others_words) << seed;
    EXPECT_EQ(pieces.stats.time_wraps, whole.stats.time_wraps) << seed;
    EXPECT_EQ(pieces.stats.time_backwards, whole.stats.time_backwards) << seed;
    EXPECT_EQ(pieces.stats.words_before_time_base, whole.stats.words_before_time_base) << seed;
  }
}

}  // namespace
}  // namespace evlink::io
