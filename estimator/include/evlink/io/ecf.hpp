// ECF ("Event Compression Format"), the codec of Metavision HDF5 files: each chunk of /CD/events
// is one ECF buffer of at most kEcfMaxEvents CD events (layout summary in docs/formats.md).
//
// Buffer layout (little-endian): u32 header (event count << 2 | mode bits), u64 timestamp origin,
// run-length coded timestamps, then coordinates and polarities in one of three layouts:
//   - kYsXsPsPacked: (y, x, p) of each event packed in 24 bits, 4 events per 3 u32;
//   - kXsPsPacked:   run-length coded ys, then (x, p) packed in 12 bits, 4 events per 3 u16;
//   - kMaskedXs:     run-length coded ys, x words carrying a 5-bit mask of the next pixels of a
//                    row, then run-length coded polarities.
// The decoder checks every read against the buffer end and every run against the event count, so
// a corrupt buffer throws FormatError instead of reading out of bounds or producing extra events.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "evlink/core/event.hpp"

namespace evlink::io {

/// Largest number of events in one ECF buffer (Metavision writes 16384 per HDF5 chunk).
inline constexpr std::size_t kEcfMaxEvents = 65535;

/// Largest x or y an ECF buffer can hold (11-bit fields).
inline constexpr std::uint16_t kEcfMaxCoordinate = 2047;

/// Coordinate/polarity layout of an ECF buffer (header bits 1 and 0).
enum class EcfMode : std::uint8_t {
  kAuto,          ///< encoder only: pick the layout from a sample of the events
  kYsXsPsPacked,  ///< header bit 1: every event's y, x, p packed in 24 bits
  kXsPsPacked,    ///< header bit 0: run-length ys, packed 12-bit (x, p)
  kMaskedXs,      ///< no bit: run-length ys, masked xs, run-length ps
};

/// What the 4-byte header of an ECF buffer says.
struct EcfHeader {
  std::size_t events = 0;
  EcfMode mode = EcfMode::kMaskedXs;
};

/// Reads the header of an ECF buffer. Throws FormatError (file, offset) when the buffer is shorter
/// than the 12 bytes of header and time origin or the count exceeds kEcfMaxEvents.
[[nodiscard]] EcfHeader ecf_read_header(std::span<const std::uint8_t> buffer, const std::string& file,
                                        std::uint64_t offset);

/// Decodes one ECF buffer and appends its events to `out` (in buffer order). `file` and `offset`
/// (the buffer's byte position in that file) only name the place in error messages. Throws
/// FormatError when the buffer is truncated, has bytes left over, or its runs disagree with
/// its event count; `out` then keeps its size from before the call.
void ecf_decode(std::span<const std::uint8_t> buffer, std::vector<Event>& out, const std::string& file,
                std::uint64_t offset);

/// The layout the encoder picks for `events` under kAuto: it samples every fourth event and
/// prefers the packed (y, x, p) layout when consecutive events rarely share a row, packed (x, p)
/// when rows are common but few events sit within 5 px right of their predecessor, else masks.
[[nodiscard]] EcfMode ecf_choose_mode(EventSpan events) noexcept;

/// Encodes a time-sorted batch of at most kEcfMaxEvents events with x, y <= kEcfMaxCoordinate,
/// p in {0, 1} and t >= 0 into one ECF buffer, in the given layout (kAuto: ecf_choose_mode).
/// Throws evlink::Error naming the event index when the batch cannot be encoded losslessly
/// (ECF itself would clamp decreasing times; this encoder refuses them).
[[nodiscard]] std::vector<std::uint8_t> ecf_encode(EventSpan events, EcfMode mode = EcfMode::kAuto);

}  // namespace evlink::io
