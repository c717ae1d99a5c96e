// CD events as text, one event per line `x,y,p,t` (p 0 OFF / 1 ON, t integer µs), the convention
// of Metavision's `metavision_file_to_csv` and of OpenEB's standalone decoders (formats.md §7).
//
// Reading (constant memory, one buffer of ReadOptions::buffer_bytes; lines up to 64 KiB):
//   - before the first event, lines starting with '%' are header lines: `%geometry:W,H` gives the
//     geometry, any other `%key:value` (or `%text`) is kept in StreamInfo::header; a first data
//     line `x,y,p,t` (a column header) is skipped;
//   - blank lines (also a blank last line), CRLF line ends, spaces or tabs around fields are fine;
//   - every line must end with a newline: text after the last one is an error, because a file
//     cut inside its last number would otherwise be read as a shorter, valid number.
// Anything else is a FormatError naming the file and the 1-based LINE: a field that is not a
// decimal integer, a field count other than 4, p not 0/1, a negative t, x or y above 65535 or
// outside the `%geometry`, and a time lower than the previous line's. Time going backwards is
// an error rather than a counted recovery because every consumer of EventSpan relies on sorted
// time and a CSV with unsorted rows is a mis-edited or mis-merged file, not sensor behaviour.
// ReadOptions::time_shift has no effect (CSV carries no time origin).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "evlink/io/event_stream.hpp"

namespace evlink::io {

/// Opens a CSV file for streaming reads. Throws IoError when it cannot be opened.
[[nodiscard]] std::unique_ptr<EventReader> open_csv_reader(const std::filesystem::path& path,
                                                           const ReadOptions& options = {});

/// Reads CSV text held in memory (fuzzing, embedded data). `text` must outlive the reader;
/// `name` is the file name used in errors (empty: "<memory>").
[[nodiscard]] std::unique_ptr<EventReader> open_csv_memory_reader(std::string_view text, std::string name = {},
                                                                  const ReadOptions& options = {});

/// Writes `%geometry:W,H` (when the geometry is known) and one `x,y,p,t` line per event.
/// write() throws FormatError (file, line) for negative or decreasing times, coordinates outside
/// a known geometry and polarities other than 0/1. Triggers are not stored (Metavision puts them
/// in a separate `_triggers.csv`); write_triggers() ignores them.
[[nodiscard]] std::unique_ptr<EventWriter> open_csv_writer(const std::filesystem::path& path, Geometry geometry);

}  // namespace evlink::io
