// Text header of Prophesee RAW files (EVT 2.0, EVT 2.1, EVT 3.0 payloads).
//
// A RAW file is a text header followed directly by the binary event words. Header lines have
// the form "% <key> <value>\n"; the header ends after the line "% end" or before the first line
// that does not start with the two bytes '%' ' ' (files from 2020 have no "% end"). Everything
// here follows Metavision's GenericHeader / PseeRawFileHeader rules, so that a file Prophesee's
// tools open is read with the same format and geometry here, with two deliberate differences:
//   * a stream whose geometry cannot be determined is accepted with Geometry{0, 0} (coordinates
//     are then only limited by the 11-bit fields) instead of being refused;
//   * the legacy "% evt" key is honoured even without a known system_ID.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>

#include "evlink/core/event.hpp"
#include "evlink/io/event_stream.hpp"

namespace evlink::io {

/// Longest header accepted (real headers are well under 1 KiB); protects against a binary file
/// full of "% " pairs being taken for an endless header.
inline constexpr std::size_t kMaxRawHeaderBytes = 1 << 20;

/// RAW encoders accept timestamps in [0, kMaxRawEncodeTimeUs) (2^40 µs, about 12.7 days). The
/// formats carry only 24 (EVT3) or 34 (EVT2/2.1) bits of time and a decoder unrolls the wraps
/// from the first TIME_HIGH on, so an absolute time is reached by stepping through every wrap
/// from 0: 2 bytes per 8.4 s in EVT3, which stays small only for bounded times.
inline constexpr TimeUs kMaxRawEncodeTimeUs = TimeUs{1} << 40;

/// The header as written in the file.
struct RawHeader {
  /// key -> value; the value is the rest of the line with runs of whitespace collapsed to one
  /// space. A key given twice keeps its last value (as Metavision's parser does).
  std::map<std::string, std::string> entries;
  std::uint64_t data_offset = 0;  ///< first byte of the binary payload
  bool has_end_marker = false;    ///< the header was closed by "% end"
};

/// Byte order of EVT 2.1 64-bit words on disk.
enum class Evt21Endianness {
  kLegacy,  ///< two little-endian uint32 halves, high half first (EVK4 / IMX636)
  kLittle,  ///< one little-endian uint64 (GenX320)
};

/// What the header says about the payload.
struct RawStreamDescription {
  Format format = Format::kEvt3;
  Geometry geometry{};  ///< {0,0} when the header does not say
  Evt21Endianness evt21_endianness = Evt21Endianness::kLittle;  ///< meaningful for kEvt21 only
};

/// Parses the header at the start of `bytes`, which hold the beginning of a file. When
/// `more_follows` is true (bytes is only a prefix) and the header may continue past the end of
/// `bytes`, returns nullopt: call again with a longer prefix. Throws FormatError(file, offset of
/// the line) for a header line that is not terminated by '\n' at the end of the file, and for a
/// header longer than kMaxRawHeaderBytes.
[[nodiscard]] std::optional<RawHeader> parse_raw_header_prefix(std::span<const std::uint8_t> bytes,
                                                               const std::string& file, bool more_follows);

/// Parses the header of a file whose whole contents (or at least whole header) are `bytes`.
[[nodiscard]] RawHeader parse_raw_header(std::span<const std::uint8_t> bytes, const std::string& file);

/// Decides format, geometry and EVT 2.1 byte order (Metavision rules: "% format NAME;k=v;...",
/// else "% evt 2.0|2.1|3.0", else the system_ID table; geometry from the format keys, "% geometry
/// WxH" and the system_ID table). Throws FormatError(file, 0, ...) when the format is missing,
/// unknown or not an event format evlink decodes, or when keys contradict each other.
[[nodiscard]] RawStreamDescription describe_raw_stream(const RawHeader& header, const std::string& file);

/// Header text for a file written by evlink: the keys Prophesee's own writer emits that Metavision
/// needs to open the file ("% format EVT3;height=720;width=1280", "% geometry", "% evt", integrator
/// names), in ASCII key order, closed by "% end". EVT 2.1 is written in legacy byte order.
/// Throws evlink::Error for a non-RAW format or an unknown geometry.
[[nodiscard]] std::string format_raw_header(Format format, Geometry geometry);

}  // namespace evlink::io
