// Prophesee RAW files (.raw): text header + EVT 3.0, EVT 2.0 or EVT 2.1 payload.
//
// Reading: the header decides the format and geometry (raw_header.hpp). The payload is read in
// chunks of ReadOptions::buffer_bytes and decoded straight into the caller's span, so memory
// stays constant whatever the file size. Errors and recoveries:
//   * a bad header (unterminated line, no or unknown format, contradicting geometry) throws
//     FormatError(path, byte offset of the header line or 0, ...);
//   * the payload itself never throws: words the decoders cannot use are skipped and counted in
//     DecodeStats (words before the first TIME_HIGH, reserved types, orphan vector words,
//     events outside the geometry or before any row address, ...);
//   * bytes after the last whole word (a file cut mid-word) are ignored and counted in
//     DecodeStats::trailing_bytes;
//   * an unreadable file throws IoError.
//
// Writing: header from format_raw_header() (Metavision's tools open it), then the encoder's
// words, through an AtomicFile (<path>.partial renamed on close()). Events are checked in
// write() (non-decreasing time, inside the geometry, t in [0, kMaxRawEncodeTimeUs)): a violation
// throws FormatError(path, index of the event in the whole stream, ...). Triggers are merged
// into the event stream by time. So that the usual "write(batch); write_triggers(triggers met
// while reading that batch)" order works, the events of the latest write() are encoded only at
// the next write() or at close(); a trigger earlier than the events before that batch can no
// longer be placed and throws FormatError(path, index of the trigger, ...).
#pragma once

#include <filesystem>
#include <memory>

#include "evlink/core/event.hpp"
#include "evlink/io/event_stream.hpp"

namespace evlink::io {

/// Opens a RAW file for streaming reads (format and geometry from its header).
[[nodiscard]] std::unique_ptr<EventReader> open_raw_reader(const std::filesystem::path& path,
                                                           const ReadOptions& options = {});

/// Creates a RAW writer; `format` is Format::kEvt3, kEvt2 or kEvt21 (EVT 2.1 is written in the
/// legacy byte order of EVK4). Throws evlink::Error for another format or a geometry that is
/// unknown or larger than 2048x2048, IoError when the file cannot be created.
[[nodiscard]] std::unique_ptr<EventWriter> open_raw_writer(const std::filesystem::path& path, Format format,
                                                           Geometry geometry);

}  // namespace evlink::io
