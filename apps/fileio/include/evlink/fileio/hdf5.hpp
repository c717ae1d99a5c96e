// Metavision HDF5 event files (`.hdf5`; formats.md §6), read with libhdf5's C API.
//
// /CD/events is read one HDF5 chunk at a time. When the dataset carries the ECF filter (0x8ECF),
// each chunk's stored bytes are fetched with H5Dread_chunk and decoded by evlink's own ECF decoder,
// so no HDF5 plugin is needed; a chunk stored with the filter skipped, or a dataset without the
// ECF filter (plain or deflate), is read through libhdf5's type conversion instead.
//   - StreamInfo::header holds the root attributes (strings, or integers/floats as text) and
//     `CD/indexes:offset` when present; geometry comes from `geometry` ("WxH") or `format`
//     ("EVT3;height=H;width=W").
//   - ReadOptions::time_shift subtracts the root attribute `time_shift` (0 when absent).
//   - /EXT_TRIGGER/events (p, t, id) go to read()'s trigger vector, each once the CD events
//     returned have reached its time (all remaining ones at the end of the stream).
//   - CD events outside a known geometry are dropped and counted (DecodeStats::out_of_bounds);
//     decreasing times (possible without ECF) are kept and counted (time_backwards).
// Errors: IoError when the file cannot be opened; FormatError (file, byte offset of the chunk
// in the file, or 0 for structural problems) for a file that is not HDF5, lacks /CD/events, has
// an unexpected type, a missing chunk, a chunk whose ECF count disagrees with the dataset, or a
// corrupt ECF chunk.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "evlink/io/event_stream.hpp"

namespace evlink::fileio {

/// Opens a Metavision HDF5 file for streaming reads. Built without libhdf5 it throws
/// evlink::Error("built without libhdf5").
[[nodiscard]] std::unique_ptr<io::EventReader> open_hdf5_reader(const std::filesystem::path& path,
                                                                const io::ReadOptions& options = {});

/// One /CD/indexes entry: the first event (by index) at or after a 2000 µs step of relative time.
struct Hdf5IndexEntry {
  std::uint64_t id = 0;  ///< event index in /CD/events
  TimeUs ts = 0;         ///< its timestamp (µs), -1 for leading entries before the first event

  friend constexpr bool operator==(const Hdf5IndexEntry&, const Hdf5IndexEntry&) = default;
};

/// The /CD/indexes dataset and its `offset` attribute (the negated time of the first event).
struct Hdf5Indexes {
  std::vector<Hdf5IndexEntry> entries;
  std::string offset;  ///< attribute text as stored ("" when absent)
};

/// Reads /CD/indexes whole (it is small: one entry per 2 ms of recording). Throws like
/// open_hdf5_reader.
[[nodiscard]] Hdf5Indexes read_hdf5_cd_indexes(const std::filesystem::path& path);

}  // namespace evlink::fileio
