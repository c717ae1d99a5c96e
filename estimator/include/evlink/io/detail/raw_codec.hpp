// What the EVT 2.0, EVT 2.1 and EVT 3.0 codecs share (internal: only evt2/evt21/evt3 derive from
// these; include the format headers, not this one).
//
// The three formats differ in their bit layout and time rules, not in what surrounds them: every
// decoder keeps the same statistics, time-base flag and time shift and skips the words before its
// first TIME_HIGH the same way; every encoder fills a growing word buffer, checks its input with
// the same rules and reports a violation with the same FormatError. That part is written once
// here so that the formats cannot drift apart in it; each format file keeps only its words.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/io/event_stream.hpp"
#include "evlink/io/raw_header.hpp"

namespace evlink::io::detail {

/// State and bookkeeping common to the RAW decoders (Evt2Decoder, Evt21Decoder, Evt3Decoder).
class RawDecoderBase {
 public:
  [[nodiscard]] const DecodeStats& stats() const noexcept { return stats_; }
  /// True once the first TIME_HIGH has been seen (words before it are skipped).
  [[nodiscard]] bool has_time_base() const noexcept { return have_time_base_; }
  /// What is subtracted from the sensor time (0 without time shift or before the time base).
  [[nodiscard]] TimeUs time_shift_us() const noexcept { return shift_; }

 protected:
  /// Coordinate limits from `geometry` (unknown: the 11-bit field range).
  RawDecoderBase(Geometry geometry, bool time_shift) noexcept;

  /// Before the time base: skips the words up to the first TIME_HIGH (they have no time; OpenEB
  /// skips them too), counting them, and returns that TIME_HIGH with has_time_base() now true.
  /// Returns nullptr, with every word consumed and counted, when `words` holds no TIME_HIGH.
  template <class Word, class IsTimeHigh>
  const Word* find_time_base(std::span<const Word> words, std::size_t& words_consumed,
                             IsTimeHigh is_time_high) noexcept {
    const Word* const end = words.data() + words.size();
    const Word* const w = std::find_if(words.data(), end, is_time_high);
    stats_.words_before_time_base += static_cast<std::uint64_t>(w - words.data());
    if (w == end) {
      words_consumed = words.size();
      stats_.words += words.size();
      return nullptr;
    }
    have_time_base_ = true;
    return w;
  }

  /// Ends a decode() call that stopped before word `w` and output slot `o`: adds the counts the
  /// hot loop kept in locals, sets `words_consumed` and returns the number of events written.
  template <class Word>
  std::size_t finish_decode(std::span<const Word> words, const Word* w, std::span<Event> out, const Event* o,
                            std::uint64_t dropped, std::uint64_t backwards, std::size_t& words_consumed) noexcept {
    stats_.out_of_bounds += dropped;
    stats_.time_backwards += backwards;
    words_consumed = static_cast<std::size_t>(w - words.data());
    stats_.words += words_consumed;
    return static_cast<std::size_t>(o - out.data());
  }

  std::uint32_t x_limit_;
  std::uint32_t y_limit_;
  bool time_shift_enabled_;
  bool have_time_base_ = false;
  TimeUs shift_ = 0;
  DecodeStats stats_;
};

/// EVT 2.0 / 2.1 decoder time: TIME_HIGH carries t bits 33..6, CD and trigger words the low 6
/// bits. Which drop of TIME_HIGH is a wrap of the 34-bit clock is each format's own rule.
struct Evt2Time {
  std::uint32_t high = 0;  ///< last TIME_HIGH payload (t bits 33..6)
  TimeUs base = 0;         ///< (wraps << 34 | high << 6) - shift

  /// The first TIME_HIGH; returns the time shift (first TIME_HIGH << 6 with `time_shift`, else 0).
  TimeUs start(std::uint32_t h, bool time_shift) noexcept {
    high = h;
    const TimeUs shift = time_shift ? static_cast<TimeUs>(h) << 6 : 0;
    base = (static_cast<TimeUs>(h) << 6) - shift;
    return shift;
  }
  /// A later TIME_HIGH; `wrap`: the format takes the drop to h for a wrap (+2^34 µs).
  void advance(std::uint32_t h, bool wrap) noexcept {
    if (wrap) base += TimeUs{1} << 34;
    base += (static_cast<TimeUs>(h) - static_cast<TimeUs>(high)) << 6;
    high = h;
  }
};

/// The open group of the EVT 2.1 and EVT 3.0 encoders: consecutive events of one (t, y, p)
/// inside one 32-pixel-aligned block in increasing x, which one vector can carry without
/// changing the event order.
struct EventGroup {
  bool open = false;
  std::uint32_t y = 0;
  std::uint32_t p = 0;
  std::uint32_t block = 0;     ///< x >> 5
  std::uint32_t mask = 0;      ///< bit n: an event at (block << 5) + n
  std::uint32_t last_bit = 0;  ///< the last event's bit: the next must be to its right
  std::uint32_t count = 0;     ///< events in the group

  /// Adds an event of the group's time when it continues the group; false otherwise.
  bool extend(std::uint32_t ex, std::uint32_t ey, std::uint32_t ep) noexcept {
    const std::uint32_t bit = ex & 31;
    if (ey != y || ep != p || (ex >> 5) != block || bit <= last_bit) return false;
    mask |= 1u << bit;
    last_bit = bit;
    ++count;
    return true;
  }
  void start(std::uint32_t ex, std::uint32_t ey, std::uint32_t ep) noexcept {
    open = true;
    y = ey;
    p = ep;
    block = ex >> 5;
    mask = 1u << (ex & 31);
    last_bit = ex & 31;
    count = 1;
  }
};

/// Throws Error unless `geometry` is known and fits the 11-bit fields (`format` names the
/// encoder in the message, e.g. "EVT3").
void check_encoder_geometry(Geometry geometry, const char* format);
/// The FormatError of a rejected event or trigger: `index` counts from the stream's start.
[[noreturn]] void throw_encode_error(const std::string& file, std::uint64_t index, const std::string& what);
std::string outside_geometry_message(std::uint32_t x, std::uint32_t y, Geometry geometry);
std::string event_time_message(TimeUs t, TimeUs previous, bool earlier);
std::string trigger_message(const TriggerEvent& trigger, int max_id);

/// Makes room for n more words after p in an encoder's buffer; returns p in the new storage.
/// The buffer only grows (its size is the capacity; the encoder tracks the used part), so that
/// the hot loops write through a pointer without a size check per word.
template <class W>
W* reserve_words(std::vector<W>& buf, W* p, std::size_t n) {
  const auto used = static_cast<std::size_t>(p - buf.data());
  if (buf.size() - used < n) buf.resize(std::max(2 * buf.size(), used + n + 4096));
  return buf.data() + used;
}

/// The word buffer and input checks common to the RAW encoders (Evt2Encoder, Evt21Encoder,
/// Evt3Encoder). The checks are inline (they run per event); their messages are built out of line.
template <class W>
class RawEncoderBase {
 public:
  using Word = W;

  /// Words produced so far and not yet cleared (host-endian values).
  [[nodiscard]] std::span<const Word> words() const noexcept { return {buf_.data(), size_}; }
  /// Forgets the words once the caller has stored them (keeps the capacity).
  void clear_words() noexcept { size_ = 0; }
  [[nodiscard]] std::uint64_t events_encoded() const noexcept { return events_; }

 protected:
  /// Throws Error for a geometry the 11-bit fields cannot hold; `file` only names the output.
  RawEncoderBase(Geometry geometry, std::string file, const char* format)
      : geometry_(geometry), file_(std::move(file)) {
    check_encoder_geometry(geometry, format);
  }

  Word* reserve(Word* p, std::size_t n) { return reserve_words(buf_, p, n); }
  /// Keeps the words before p (the events before the bad one stay encoded), then throws.
  [[noreturn]] void fail(Word* p, std::uint64_t index, const std::string& what) {
    size_ = static_cast<std::size_t>(p - buf_.data());
    throw_encode_error(file_, index, what);
  }
  void check_position(Word* p, std::uint64_t index, std::uint32_t x, std::uint32_t y) {
    if (x >= geometry_.width || y >= geometry_.height) fail(p, index, outside_geometry_message(x, y, geometry_));
  }
  /// For an event whose time differs from the last one's (or the first event).
  void check_event_time(Word* p, std::uint64_t index, TimeUs t) {
    if (started_ && t < t_) fail(p, index, event_time_message(t, t_, true));
    if (t < 0 || t >= kMaxRawEncodeTimeUs) fail(p, index, event_time_message(t, t_, false));
  }
  /// Channel id in 0..max_id, time in order and in range.
  void check_trigger(Word* p, const TriggerEvent& trigger, int max_id) {
    if (trigger.id < 0 || trigger.id > max_id ||
        (started_ && trigger.t < t_) || trigger.t < 0 || trigger.t >= kMaxRawEncodeTimeUs) {
      fail(p, triggers_, trigger_message(trigger, max_id));
    }
  }

  Geometry geometry_;
  std::string file_;
  std::vector<Word> buf_;
  std::size_t size_ = 0;
  std::uint64_t events_ = 0;
  std::uint64_t triggers_ = 0;
  // What a decoder knows after the words written so far.
  bool started_ = false;
  TimeUs t_ = 0;  // time of the last event or trigger
};

}  // namespace evlink::io::detail
