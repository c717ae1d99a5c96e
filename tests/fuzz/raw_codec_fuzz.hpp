// Shared body of the EVT 2.0 / 2.1 / 3.0 libFuzzer targets (evt*_fuzz.cpp).
//
// Input: a RAW file (header + payload, as scripts/fuzz seeds them) or bare payload words. The
// last byte chooses the decoding options. Checks, beyond "no crash": decoding in fuzzer-chosen
// buffer and output pieces gives exactly the one-shot result; all words are accounted for; every
// event is inside the geometry with polarity 0/1; time-sorted decoded events survive
// encode -> decode unchanged.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/core/event.hpp"
#include "evlink/io/raw_header.hpp"

namespace evlink::fuzz {

/// What the decoder targets decode: payload words, geometry and stream options.
struct RawInput {
  std::span<const std::uint8_t> payload;
  Geometry geometry;
  io::Evt21Endianness endianness = io::Evt21Endianness::kLittle;
  bool time_shift = false;
  std::size_t chunk_words = 1;  // words per decode() call in the piecewise pass
  std::size_t out_extra = 0;    // output slots beyond the decoder's minimum in that pass
};

/// Splits an input: with a parseable header of `format`, its payload and geometry; otherwise
/// the whole input is payload and the geometry is one of a few fixed ones.
inline RawInput split_input(const std::uint8_t* data, std::size_t size, io::Format format) {
  RawInput in;
  const std::uint8_t options = size > 0 ? data[size - 1] : 0;
  static constexpr Geometry kGeometries[] = {{}, kEvk4Geometry, {640, 480}, {33, 7}};
  in.geometry = kGeometries[options & 3];
  in.endianness = (options & 4) != 0 ? io::Evt21Endianness::kLegacy : io::Evt21Endianness::kLittle;
  in.time_shift = (options & 8) != 0;
  in.chunk_words = 1 + (options >> 4) * 7;
  in.out_extra = options >> 3;
  in.payload = std::span(data, size);
  try {
    const io::RawHeader h = io::parse_raw_header(in.payload, "fuzz.raw");
    if (h.data_offset > 0) {
      const io::RawStreamDescription d = io::describe_raw_stream(h, "fuzz.raw");
      if (d.format == format) {
        in.payload = in.payload.subspan(h.data_offset);
        in.geometry = d.geometry;
        in.endianness = d.evt21_endianness;
      }
    }
  } catch (const FormatError&) {
    // Not a RAW header: decode everything as payload.
  }
  return in;
}

/// Payload bytes as whole host-order words (RAW words are little-endian; fuzzing runs on x86).
template <class W>
std::vector<W> words_of(std::span<const std::uint8_t> payload) {
  std::vector<W> words(payload.size() / sizeof(W));
  if (!words.empty()) std::memcpy(words.data(), payload.data(), words.size() * sizeof(W));
  return words;
}

struct Decoded {
  std::vector<Event> events;
  std::vector<TriggerEvent> triggers;
  io::DecodeStats stats;
};

template <class Decoder, class W>
Decoded decode_pieces(Decoder d, const std::vector<W>& words, std::size_t chunk, std::size_t out_size) {
  Decoded r;
  std::vector<Event> out(out_size);
  for (std::size_t pos = 0; pos < words.size();) {
    const std::size_t end = words.size() - pos > chunk ? pos + chunk : words.size();
    while (pos < end) {
      std::size_t consumed = 0;
      const std::size_t n = d.decode(std::span(words).subspan(pos, end - pos), out, consumed, &r.triggers);
      if (consumed == 0) __builtin_trap();  // no progress although kMinOutputSpace slots are free
      r.events.insert(r.events.end(), out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n));
      pos += consumed;
    }
  }
  r.stats = d.stats();
  return r;
}

inline bool same_stats(const io::DecodeStats& a, const io::DecodeStats& b) {
  return a.words == b.words && a.words_before_time_base == b.words_before_time_base &&
         a.out_of_bounds == b.out_of_bounds && a.reserved_words == b.reserved_words &&
         a.orphan_vectors == b.orphan_vectors && a.time_backwards == b.time_backwards &&
         a.time_wraps == b.time_wraps && a.others_words == b.others_words && a.erc_in_count == b.erc_in_count &&
         a.erc_out_count == b.erc_out_count;
}

/// The checks above for one codec; make_decoder(time_shift) / make_encoder() build fresh codecs.
template <class W, class MakeDecoder, class MakeEncoder>
void check_codec(const RawInput& in, MakeDecoder make_decoder, MakeEncoder make_encoder) {
  const std::vector<W> words = words_of<W>(in.payload);
  using Decoder = decltype(make_decoder(false));
  const Decoded whole = decode_pieces(make_decoder(in.time_shift), words, words.size() + 1, 4096);
  const Decoded split =
      decode_pieces(make_decoder(in.time_shift), words, in.chunk_words, Decoder::kMinOutputSpace + in.out_extra);
  if (whole.events != split.events || whole.triggers != split.triggers || !same_stats(whole.stats, split.stats)) {
    __builtin_trap();
  }
  if (whole.stats.words != words.size()) __builtin_trap();
  const std::uint16_t w = in.geometry.known() ? in.geometry.width : 2048;
  const std::uint16_t h = in.geometry.known() ? in.geometry.height : 2048;
  for (const Event& e : whole.events) {
    if (e.x >= w || e.y >= h || (e.p != 0 && e.p != 1) || e.reserved != 0) __builtin_trap();
  }

  if (!in.geometry.known() || in.geometry.width > 2048 || in.geometry.height > 2048 || whole.events.empty() ||
      !is_time_sorted(whole.events) || whole.events.front().t < 0 ||
      whole.events.back().t >= io::kMaxRawEncodeTimeUs) {
    return;
  }
  auto enc = make_encoder();
  enc.encode(whole.events);
  enc.finish();
  const std::vector<W> again(enc.words().begin(), enc.words().end());
  // The encoder writes the times it is given: decode them back without a shift.
  if (decode_pieces(make_decoder(false), again, again.size() + 1, 4096).events != whole.events) __builtin_trap();
}

}  // namespace evlink::fuzz
