// EVT 2.1: Prophesee's 64-bit vectorised event words.
//
// A CD word holds a row y, a 32-pixel group starting at x, a polarity, the low 6 bits of time
// and a 32-bit valid mask (bit n: an event at x + n). Time is as in EVT 2.0 (TIME_HIGH = bits
// 33..6), except that OpenEB's EVT 2.1 decoder takes only a drop of the full range for a wrap.
// Words are handled here as the 64-bit little-endian value of their 8 bytes on disk; with the
// "legacy" byte order (EVK4 / IMX636: two LE uint32, high half first) that value holds the high
// half in its low 32 bits. Payload decoding never throws; anomalies are counted in DecodeStats.
//
// Evt21Encoder groups consecutive events of one (t, y, p) inside one 32-pixel-aligned block in
// increasing x into one word, so event order is preserved exactly; TIME_HIGH as Evt2Encoder.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/io/event_stream.hpp"
#include "evlink/io/raw_header.hpp"

namespace evlink::io {

/// EVT 2.1 word types (bits 63..60 of the logical word).
namespace evt21 {
inline constexpr unsigned kCdOff = 0x0;
inline constexpr unsigned kCdOn = 0x1;
inline constexpr unsigned kTimeHigh = 0x8;
inline constexpr unsigned kExtTrigger = 0xA;
inline constexpr unsigned kOthers = 0xE;
inline constexpr unsigned kContinued = 0xF;
inline constexpr unsigned kMasterInCdEventCount = 0x0014;
inline constexpr unsigned kMasterRateControlCdEventCount = 0x0016;
}  // namespace evt21

class Evt21Decoder {
 public:
  using Word = std::uint64_t;
  /// decode() writes only while at least this many output slots are free (one word's worth).
  static constexpr std::size_t kMinOutputSpace = 32;

  /// Events outside `geometry` are dropped and counted. `time_shift` subtracts
  /// first TIME_HIGH << 6.
  explicit Evt21Decoder(Evt21Endianness endianness, Geometry geometry = {}, bool time_shift = false) noexcept;

  /// Decodes words until they are exhausted or fewer than kMinOutputSpace output slots are free.
  /// Sets `words_consumed`; returns the number of events written; appends triggers to
  /// *triggers when not null. Never throws on any input.
  std::size_t decode(std::span<const Word> words, std::span<Event> out, std::size_t& words_consumed,
                     std::vector<TriggerEvent>* triggers = nullptr);

  [[nodiscard]] const DecodeStats& stats() const noexcept { return stats_; }
  [[nodiscard]] bool has_time_base() const noexcept { return have_time_base_; }
  [[nodiscard]] TimeUs time_shift_us() const noexcept { return shift_; }

 private:
  bool legacy_;
  std::uint32_t x_limit_;
  std::uint32_t y_limit_;
  bool time_shift_enabled_;
  bool have_time_base_ = false;
  std::uint32_t high_ = 0;  // last TIME_HIGH payload (t bits 33..6)
  TimeUs base_ = 0;         // (wraps << 34 | high << 6) - shift
  TimeUs shift_ = 0;
  TimeUs last_t_;
  DecodeStats stats_;
};

class Evt21Encoder {
 public:
  using Word = std::uint64_t;
  /// Largest trigger channel id the format can carry.
  static constexpr int kMaxTriggerId = 31;

  /// `file` only names the output in error messages.
  explicit Evt21Encoder(Evt21Endianness endianness, Geometry geometry, std::string file = {});

  /// Appends the words of `events` (non-decreasing time together with the triggers, t in
  /// [0, kMaxRawEncodeTimeUs), inside the geometry); throws FormatError(file, index of the event
  /// in the whole stream, ...) otherwise, after having encoded the events before it.
  void encode(EventSpan events);
  /// Appends one EXT_TRIGGER (channel id 0..31), not earlier than the last event or trigger.
  void encode_trigger(const TriggerEvent& trigger);
  /// Emits the pending vector word. Call once after the last event.
  void finish();

  /// Words produced so far (64-bit little-endian value of the 8 bytes to store).
  [[nodiscard]] std::span<const Word> words() const noexcept { return {buf_.data(), size_}; }
  void clear_words() noexcept { size_ = 0; }
  [[nodiscard]] std::uint64_t events_encoded() const noexcept { return events_; }

 private:
  Word* reserve(Word* p, std::size_t n);
  Word* advance_time(Word* p, TimeUs t);
  Word* flush_group(Word* p);
  [[nodiscard]] Word store(std::uint32_t high_half, std::uint32_t low_half) const noexcept;
  [[noreturn]] void fail(Word* p, std::uint64_t index, const std::string& what);

  bool legacy_;
  Geometry geometry_;
  std::string file_;
  std::vector<Word> buf_;
  std::size_t size_ = 0;
  std::uint64_t events_ = 0;
  std::uint64_t triggers_ = 0;
  bool started_ = false;
  std::int64_t high_ = 0;  // t >> 6 as the decoder knows it, including the wrap count
  TimeUs t_ = 0;
  bool group_open_ = false;
  std::uint32_t group_y_ = 0;
  std::uint32_t group_p_ = 0;
  std::uint32_t group_block_ = 0;
  std::uint32_t group_mask_ = 0;
  std::uint32_t group_last_bit_ = 0;
};

}  // namespace evlink::io
