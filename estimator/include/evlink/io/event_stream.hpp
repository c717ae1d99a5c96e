// Streaming event readers and writers: the one interface every file format implements.
//
// Readers hold constant memory whatever the file size: they decode a fixed-size input buffer at
// a time into the caller's output span. Writers write to "<path>.partial" and rename it to
// <path> in close(); a writer destroyed without close() (an exception unwound it) removes the
// partial file, so a failed conversion never leaves a truncated output behind.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "evlink/core/event.hpp"

namespace evlink::io {

enum class Format { kEvt3, kEvt2, kEvt21, kDat, kCsv, kHdf5 };

/// Short lower-case name ("evt3", "evt2", "evt21", "dat", "csv", "hdf5").
[[nodiscard]] const char* format_name(Format f) noexcept;

/// Counted recoveries: input that was skipped or repaired instead of failing (documented in
/// docs/formats.md). A correct file from a real camera has all of these at 0 except
/// `words_before_time_base` (OpenEB skips those too) and `others_words`.
struct DecodeStats {
  std::uint64_t words = 0;                   ///< raw words (or records/lines) read
  std::uint64_t words_before_time_base = 0;  ///< skipped before the first TIME_HIGH
  std::uint64_t out_of_bounds = 0;           ///< CD events dropped: x >= width or y >= height
  std::uint64_t reserved_words = 0;          ///< words of reserved/unknown types, ignored
  std::uint64_t orphan_vectors = 0;          ///< EVT3 vector words without a VECT_BASE_X, ignored
  std::uint64_t time_backwards = 0;          ///< timestamps lower than the previous one (kept as is)
  std::uint64_t time_wraps = 0;              ///< sensor counter wraps unrolled (24-bit EVT3, 34-bit EVT2)
  std::uint64_t others_words = 0;            ///< OTHERS/monitoring words (with their CONTINUED words)
  std::uint64_t trailing_bytes = 0;          ///< bytes after the last whole word (file truncated mid-word)
  std::uint64_t erc_in_count = 0;            ///< sum of ERC "CD in" counters (EVT3 OTHERS 0x014)
  std::uint64_t erc_out_count = 0;           ///< sum of ERC "CD out" counters (EVT3 OTHERS 0x016)
};

/// What a reader knows about its stream.
struct StreamInfo {
  Format format = Format::kEvt3;
  Geometry geometry{};                         ///< {0,0} when the file does not say
  std::map<std::string, std::string> header;   ///< text header key -> value (RAW/DAT), or attributes
  std::uint64_t data_offset = 0;               ///< first byte of binary payload
};

/// Options shared by all readers.
struct ReadOptions {
  /// Metavision SDK's default for *files*: subtract the stream's time origin so that the first
  /// events are near 0 (EVT3: (first TIME_HIGH - 1) << 12; EVT2/2.1: first TIME_HIGH << 6;
  /// HDF5: the root "time_shift"). Off by default: evlink reports absolute sensor time.
  bool time_shift = false;
  /// Bytes of input decoded per refill (memory use is about this plus the caller's span).
  std::size_t buffer_bytes = 1 << 20;
};

class EventReader {
 public:
  virtual ~EventReader() = default;
  EventReader() = default;
  EventReader(const EventReader&) = delete;
  EventReader& operator=(const EventReader&) = delete;

  [[nodiscard]] virtual const StreamInfo& info() const noexcept = 0;

  /// Decodes up to out.size() events into out, in stream order; returns how many were written.
  /// Returns 0 only at the end of the stream. Trigger events met on the way are appended to
  /// *triggers when it is not null. Throws FormatError (file, byte offset) on input it cannot
  /// decode.
  virtual std::size_t read(std::span<Event> out, std::vector<TriggerEvent>* triggers = nullptr) = 0;

  [[nodiscard]] virtual const DecodeStats& stats() const noexcept = 0;
};

class EventWriter {
 public:
  virtual ~EventWriter() = default;
  EventWriter() = default;
  EventWriter(const EventWriter&) = delete;
  EventWriter& operator=(const EventWriter&) = delete;

  /// Appends events. Throws FormatError when an event's time
  /// is lower than the previous one or its coordinates are outside the geometry.
  virtual void write(EventSpan events) = 0;
  /// Appends trigger events (formats without triggers ignore them and count them).
  virtual void write_triggers(std::span<const TriggerEvent> triggers) = 0;
  /// Flushes and atomically publishes the file. Must be called once; writing after it throws.
  virtual void close() = 0;
};

}  // namespace evlink::io
