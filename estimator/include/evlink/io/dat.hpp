// Legacy Prophesee DAT files (`.dat`, `_cd.dat`, `_td.dat`, `_trigger.dat`; formats.md §5).
//
// Layout: `% key value` header lines (the RAW rules: a line belongs to the header when it starts
// with the two bytes "% "; `% end` closes it), then one byte event type and one byte event size,
// then 8-byte little-endian records `u32 t; u32 w` with, for CD (types 0 and 12),
// x = w & 0x3FFF, y = (w >> 14) & 0x3FFF, p = w >> 28, and for triggers (type 14) p = w & 0xF,
// id = (w >> 26) & 0x3F.
//
// Reading (constant memory, one buffer of ReadOptions::buffer_bytes):
//   - geometry comes from `% Width` / `% Height` when present ({0,0} otherwise);
//   - CD events outside a known geometry are dropped and counted (DecodeStats::out_of_bounds);
//   - the 32-bit time is unrolled: a drop by more than 2^31 µs is a counter wrap (+2^32,
//     DecodeStats::time_wraps); a smaller drop is kept as is and counted (time_backwards);
//   - a file cut inside a record loses that record, counted in DecodeStats::trailing_bytes;
//   - a trigger file (type 14) yields no CD events; its triggers go to read()'s trigger vector;
//   - ReadOptions::time_shift has no effect (DAT writers already store time from the origin).
// FormatError (file, byte offset) for: a header line without end or longer than the buffer, a bad
// Width/Height value, no type/size bytes, an unknown type, a size other than 8, a polarity nibble
// other than 0 or 1.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>

#include "evlink/io/event_stream.hpp"

namespace evlink::io {

/// Opens a DAT file for streaming reads. Throws IoError when it cannot be opened.
[[nodiscard]] std::unique_ptr<EventReader> open_dat_reader(const std::filesystem::path& path,
                                                           const ReadOptions& options = {});

/// Reads DAT content held in memory (fuzzing, embedded data). `data` must outlive the reader;
/// `name` is the file name used in errors (empty: "<memory>").
[[nodiscard]] std::unique_ptr<EventReader> open_dat_memory_reader(std::span<const std::uint8_t> data,
                                                                  std::string name = {},
                                                                  const ReadOptions& options = {});

/// Writes a CD DAT file (type 12, EventCD) the way Metavision does: header lines `% Height`,
/// `% Version 2`, `% Width`, `% date` (UTC) and `% end` (Height/Width only when the geometry is
/// known). write() throws FormatError for negative or decreasing times, coordinates outside the
/// geometry or above 14 bits, and for times the 32-bit field cannot carry: the first event must
/// be below 2^32 µs, and a step that crosses a multiple of 2^32 µs must be shorter than 2^31 µs
/// (so the reader's wrap unrolling restores it). Triggers are not stored (DAT keeps them in a
/// separate `_trigger.dat`); write_triggers() ignores them.
[[nodiscard]] std::unique_ptr<EventWriter> open_dat_writer(const std::filesystem::path& path, Geometry geometry);

}  // namespace evlink::io
