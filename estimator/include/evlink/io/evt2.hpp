// EVT 2.0: Prophesee's 32-bit event words (Gen3 sensors; IMX636 can also stream it).
//
// Each CD word carries the low 6 bits of its timestamp; TIME_HIGH carries bits 33..6. The 34-bit
// time is unrolled with OpenEB's rule: a TIME_HIGH lower than the previous one by at least
// (2^28 - 1) * 64 - 10000 µs is a wrap (+2^34 µs); any smaller drop is kept as time going
// backwards (and counted). Payload decoding never throws; anomalies are counted in DecodeStats.
//
// Evt2Encoder writes one TIME_HIGH each time bits 33..6 change, plus the pair
// TIME_HIGH(2^28 - 1), TIME_HIGH(0) at every 2^34 µs wrap. (OpenEB's HAL encoder repeats
// TIME_HIGH every 16 µs; decoders need only the changes, and repeating it would make long idle
// gaps cost 250 KB/s.)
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

/// EVT 2.0 word types (bits 31..28).
namespace evt2 {
inline constexpr unsigned kCdOff = 0x0;
inline constexpr unsigned kCdOn = 0x1;
inline constexpr unsigned kTimeHigh = 0x8;
inline constexpr unsigned kExtTrigger = 0xA;
inline constexpr unsigned kImu = 0xD;
inline constexpr unsigned kOthers = 0xE;
inline constexpr unsigned kContinued = 0xF;
/// OTHERS subtypes carrying ERC counters (count in the next CONTINUED word, 22 bits).
inline constexpr unsigned kMasterInCdEventCount = 0x0014;
inline constexpr unsigned kMasterRateControlCdEventCount = 0x0016;
}  // namespace evt2

class Evt2Decoder : public detail::RawDecoderBase {
 public:
  using Word = std::uint32_t;
  /// decode() writes only while at least this many output slots are free.
  static constexpr std::size_t kMinOutputSpace = 32;

  /// Events outside `geometry` are dropped and counted (unknown geometry: no limit beyond the
  /// 11-bit fields). `time_shift` subtracts first TIME_HIGH << 6, as Metavision does for files.
  explicit Evt2Decoder(Geometry geometry = {}, bool time_shift = false) noexcept;

  /// Decodes words until they are exhausted or fewer than kMinOutputSpace output slots are free.
  /// Sets `words_consumed`; returns the number of events written; appends triggers to
  /// *triggers when not null. Never throws on any input.
  std::size_t decode(std::span<const Word> words, std::span<Event> out, std::size_t& words_consumed,
                     std::vector<TriggerEvent>* triggers = nullptr);

  // stats(), has_time_base(), time_shift_us(): detail::RawDecoderBase.

 private:
  detail::Evt2Time time_;
  TimeUs last_t_;               // last CD event time, for time_backwards
  unsigned others_subtype_ = 0;
  bool others_pending_ = false;  // an OTHERS waits for its CONTINUED word
  unsigned imu_pending_ = 0;     // CONTINUED words still expected after an IMU word
};

class Evt2Encoder : public detail::RawEncoderBase<std::uint32_t> {
 public:
  using Word = std::uint32_t;
  /// Largest trigger channel id the format can carry.
  static constexpr int kMaxTriggerId = 31;

  /// `file` only names the output in error messages.
  explicit Evt2Encoder(Geometry geometry, std::string file = {});

  /// Appends the words of `events` (non-decreasing time together with the triggers, t in
  /// [0, kMaxRawEncodeTimeUs), inside the geometry); throws FormatError(file, index of the event
  /// in the whole stream, ...) otherwise, after having encoded the events before it.
  void encode(EventSpan events);
  /// Appends one EXT_TRIGGER (channel id 0..31), not earlier than the last event or trigger.
  void encode_trigger(const TriggerEvent& trigger);
  /// Nothing is pending in EVT 2.0; present so that all RAW encoders have the same interface.
  void finish() noexcept {}

  // words(), clear_words(), events_encoded(): detail::RawEncoderBase.

 private:
  Word* advance_time(Word* p, TimeUs t);

  std::int64_t high_ = 0;  // t >> 6 as the decoder knows it, including the wrap count
};

}  // namespace evlink::io
