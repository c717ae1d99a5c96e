// Helpers shared by the EVT 2.0 / 2.1 / 3.0 codec tests (evt2_test, evt21_test, evt3_test and
// the typed tests of raw_codec_test): the three decoders and encoders have one interface, so
// feeding them in pieces, reading a RAW file's payload and summing a decoded stream are written
// once here.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iterator>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/io/event_stream.hpp"
#include "evlink/io/raw_header.hpp"
#include "testing/shared_data.hpp"

namespace evlink::io::codec_testing {

struct Decoded {
  std::vector<Event> events;
  std::vector<TriggerEvent> triggers;
  DecodeStats stats;
};

/// Decodes `words` handed over `chunk` words at a time (0: all at once) into an output span of
/// `out_size` slots, the way RawReader drives a decoder. Every call must consume at least one
/// word (a decoder that stalls fails the test instead of looping).
template <class Decoder>
Decoded decode_in_chunks(Decoder decoder, std::span<const typename Decoder::Word> words, std::size_t chunk = 0,
                         std::size_t out_size = 4096) {
  Decoded r;
  std::vector<Event> out(out_size);
  if (chunk == 0) chunk = words.size() + 1;
  for (std::size_t pos = 0; pos < words.size();) {
    const auto piece = words.subspan(pos, std::min(chunk, words.size() - pos));
    for (std::size_t used = 0; used < piece.size();) {
      std::size_t consumed = 0;
      const std::size_t n = decoder.decode(piece.subspan(used), out, consumed, &r.triggers);
      EXPECT_GT(consumed, 0u);
      if (consumed == 0) return r;
      r.events.insert(r.events.end(), out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n));
      used += consumed;
    }
    pos += piece.size();
  }
  r.stats = decoder.stats();
  return r;
}

/// All words an encoder makes for `events` (encode() then finish()).
template <class Encoder>
std::vector<typename Encoder::Word> encode_all(Encoder encoder, EventSpan events) {
  encoder.encode(events);
  encoder.finish();
  return {encoder.words().begin(), encoder.words().end()};
}

/// The payload of a RAW file: the words after its header, little-endian on disk (for EVT 2.1,
/// the 64-bit little-endian value of each 8 bytes).
template <class W>
std::vector<W> payload_words(const std::filesystem::path& path) {
  const std::string data = evlink::testing::read_file(path);
  const auto bytes = std::span(reinterpret_cast<const std::uint8_t*>(data.data()), data.size());
  const RawHeader h = parse_raw_header(bytes, path.string());
  std::vector<W> words((data.size() - h.data_offset) / sizeof(W));
  for (std::size_t i = 0; i < words.size(); ++i) {
    const std::uint8_t* b = bytes.data() + h.data_offset + sizeof(W) * i;
    W v = 0;
    for (std::size_t k = 0; k < sizeof(W); ++k) v = static_cast<W>(v | (W{b[k]} << (8 * k)));
    words[i] = v;
  }
  return words;
}

/// What OpenEB's decoder gives for a camera file: the columns every format's reference table
/// starts with.
struct ReferenceCounts {
  const char* file;
  std::size_t words;
  std::size_t events;
  std::uint64_t on;
  std::uint64_t sum_x;
  std::uint64_t sum_y;
  std::uint64_t sum_t;
};

/// Checks a decoded camera file against its reference counts, and that it decoded as a correct
/// camera file does: nothing recovered but the OTHERS words.
inline ::testing::AssertionResult matches_reference(std::span<const Event> events, const DecodeStats& stats,
                                                    std::size_t words, const ReferenceCounts& x) {
  std::uint64_t on = 0, sum_x = 0, sum_y = 0, sum_t = 0;
  for (const Event& e : events) {
    on += e.p == 1 ? 1 : 0;
    sum_x += e.x;
    sum_y += e.y;
    sum_t += static_cast<std::uint64_t>(e.t);
  }
  const std::uint64_t got[] = {words, events.size(), on, sum_x, sum_y, sum_t, stats.words,
                               stats.words_before_time_base, stats.out_of_bounds, stats.reserved_words,
                               stats.time_backwards};
  const std::uint64_t want[] = {x.words, x.events, x.on, x.sum_x, x.sum_y, x.sum_t, x.words, 0, 0, 0, 0};
  const char* const names[] = {"words", "events", "on", "sum_x", "sum_y", "sum_t", "stats.words",
                               "words_before_time_base", "out_of_bounds", "reserved_words", "time_backwards"};
  for (std::size_t i = 0; i < std::size(got); ++i) {
    if (got[i] != want[i]) {
      return ::testing::AssertionFailure() << x.file << ": " << names[i] << " " << got[i] << ", expected " << want[i];
    }
  }
  return ::testing::AssertionSuccess();
}

/// Decodes `words` again in `rounds` random pieces (1..97 words) into random output spans
/// (32..70 slots, as small as decoders accept): buffer boundaries anywhere give `whole` again.
template <class Decode, class W>
void expect_same_in_random_pieces(Decode decode, std::span<const W> words, const Decoded& whole, unsigned seed,
                                  int rounds = 3) {
  std::mt19937 rng(seed);
  for (int round = 0; round < rounds; ++round) {
    const std::size_t chunk = std::uniform_int_distribution<std::size_t>(1, 97)(rng);
    const std::size_t out = std::uniform_int_distribution<std::size_t>(32, 70)(rng);
    const Decoded c = decode(words, chunk, out);
    EXPECT_EQ(c.events, whole.events) << chunk << " " << out;
    EXPECT_EQ(c.triggers, whole.triggers);
    EXPECT_EQ(c.stats.others_words, whole.stats.others_words);
    EXPECT_EQ(c.stats.erc_in_count, whole.stats.erc_in_count);
  }
}

}  // namespace evlink::io::codec_testing
