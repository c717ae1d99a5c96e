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
#include "evlink/io/detail/raw_codec.hpp"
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

class Evt21Decoder : public detail::RawDecoderBase {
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

  // stats(), has_time_base(), time_shift_us(): detail::RawDecoderBase.

 private:
  bool legacy_;
  detail::Evt2Time time_;
  TimeUs last_t_;
};

class Evt21Encoder : public detail::RawEncoderBase<std::uint64_t> {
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

  // words() (each the 64-bit little-endian value of the 8 bytes to store), clear_words(),
  // events_encoded(): detail::RawEncoderBase.

 private:
  Word* advance_time(Word* p, TimeUs t);
  Word* flush_group(Word* p);
  [[nodiscard]] Word store(std::uint32_t high_half, std::uint32_t low_half) const noexcept;

  bool legacy_;
  std::int64_t high_ = 0;  // t >> 6 as the decoder knows it, including the wrap count
  detail::EventGroup group_;
};

}  // namespace evlink::io
