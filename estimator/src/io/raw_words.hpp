// Helpers shared by the EVT 2.0 / 2.1 / 3.0 codecs (internal; the classes they share are in
// evlink/io/detail/raw_codec.hpp).
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/io/detail/raw_codec.hpp"

namespace evlink::io::detail {

/// All three formats have 11-bit x and y fields.
inline constexpr std::uint32_t kCoordinateLimit = 2048;

/// Exclusive bound for a coordinate: the geometry's size, or the field range when unknown.
constexpr std::uint32_t coordinate_limit(std::uint16_t size) noexcept {
  return size == 0 ? kCoordinateLimit : std::min<std::uint32_t>(size, kCoordinateLimit);
}

/// Writes one event from its packed head (x | y << 16 | p << 32) and time. Decoders write a
/// candidate event for many words and advance the output only for real ones, so this must be
/// cheap: one 8-byte store of the head on little-endian hosts (Event: x@0, y@2, p@4, reserved@6).
inline void put_packed(Event* o, std::uint64_t head, TimeUs t) noexcept {
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(static_cast<void*>(o), &head, sizeof head);
  } else {
    o->x = static_cast<std::uint16_t>(head);
    o->y = static_cast<std::uint16_t>(head >> 16);
    o->p = static_cast<std::int16_t>(head >> 32);
    o->reserved = 0;
  }
  o->t = t;
}

inline void put_event(Event* o, std::uint32_t x, std::uint32_t y, std::uint32_t p, TimeUs t) noexcept {
  put_packed(o, x | (y << 16) | (std::uint64_t{p} << 32), t);
}

/// Bounds test of packed xy = x | y << 16 values without a branch per event: accumulate
/// `acc |= xy + bounds_bias(x_limit, y_limit)` over a run, then (acc & kOutOfBoundsBits) != 0
/// iff some x >= x_limit or y >= y_limit. Each 16-bit lane becomes v + 0x8000 - limit, whose top
/// bit is set exactly when v >= limit; this needs x, y < 0x8000 and limits in 1..0x8000 (then no
/// lane carries into the next).
constexpr std::uint32_t bounds_bias(std::uint32_t x_limit, std::uint32_t y_limit) noexcept {
  return 0x80008000u - (x_limit | (y_limit << 16));
}
inline constexpr std::uint32_t kOutOfBoundsBits = 0x80008000u;

/// Reverses the bytes of an unsigned word (RAW files are little-endian).
template <class W>
constexpr W byte_swap(W v) noexcept {
  W r = 0;
  for (std::size_t i = 0; i < sizeof(W); ++i) {
    r = static_cast<W>((r << 8) | (v & 0xFF));
    v = static_cast<W>(v >> 8);
  }
  return r;
}

/// TIME_HIGH payload of EVT 2.0 and 2.1: t bits 33..6.
inline constexpr std::uint32_t kEvt2HighMask = 0x0FFFFFFF;

/// EVT 2.0 and 2.1 encoders (same TIME_HIGH): appends the TIME_HIGH words that take a decoder
/// from `high` (t >> 6 as it knows it, including the wrap count) to t >> 6, and updates `high`
/// and `started`; `time_high(payload)` makes one word. Each 2^34 µs wrap is written as
/// TIME_HIGH(max), TIME_HIGH(0): the only drop OpenEB's EVT2 and EVT2.1 decoders both take for a
/// wrap. A first time beyond 2^34 is reached from 0.
template <class W, class TimeHighWord>
W* advance_evt2_time(std::vector<W>& buf, W* p, TimeUs t, bool& started, std::int64_t& high,
                     TimeHighWord time_high) {
  const std::int64_t h = t >> 6;
  p = reserve_words(buf, p, static_cast<std::size_t>(2 * ((h >> 28) - (started ? high >> 28 : 0)) + 4));
  if (!started) {
    high = h <= kEvt2HighMask ? h : 0;
    *p++ = time_high(static_cast<std::uint64_t>(high));
    started = true;
  }
  while ((h >> 28) > (high >> 28)) {
    if ((high & kEvt2HighMask) != kEvt2HighMask) *p++ = time_high(kEvt2HighMask);
    high = ((high >> 28) + 1) << 28;
    *p++ = time_high(0);
  }
  if (h != high) {
    high = h;
    *p++ = time_high(static_cast<std::uint64_t>(h));
  }
  return p;
}

}  // namespace evlink::io::detail
