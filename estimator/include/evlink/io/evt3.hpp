// EVT 3.0: Prophesee's 16-bit vectorised event words (IMX636 / EVK4 default).
//
// Evt3Decoder turns a stream of words into Events, keeping all state (time, row, vector base,
// pending OTHERS continuation) across calls, so a file can be decoded one buffer at a time.
// Time follows OpenEB's HAL decoder: the 24-bit sensor time is unrolled by a loop counter that
// advances only when TIME_HIGH drops by at least half its range; a TIME_HIGH change resets the
// low 12 bits until the next TIME_LOW; a decreasing TIME_LOW is *not* an overflow (IMX636 emits
// such pairs). Nothing in the payload is fatal: every anomaly is skipped and counted in
// DecodeStats (see the field comments there).
//
// Evt3Encoder writes words the HAL decodes: TIME_HIGH when bits 23..12 change (stepping through
// every 24-bit wrap), TIME_LOW when bits 11..0 change, ADDR_Y when the row changes, and, like an
// IMX636, a VECT_BASE_X + VECT_12 + VECT_12 + VECT_8 vector for a run of same-time, same-row,
// same-polarity events inside one 32-pixel-aligned block whenever that takes fewer words than
// one ADDR_X per event. Event order is preserved exactly.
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

/// EVT 3.0 word types (bits 15..12 of a word).
namespace evt3 {
inline constexpr unsigned kAddrY = 0x0;
inline constexpr unsigned kAddrX = 0x2;
inline constexpr unsigned kVectBaseX = 0x3;
inline constexpr unsigned kVect12 = 0x4;
inline constexpr unsigned kVect8 = 0x5;
inline constexpr unsigned kTimeLow = 0x6;
inline constexpr unsigned kContinued4 = 0x7;
inline constexpr unsigned kTimeHigh = 0x8;
inline constexpr unsigned kExtTrigger = 0xA;
inline constexpr unsigned kOthers = 0xE;
inline constexpr unsigned kContinued12 = 0xF;
/// OTHERS subtypes carrying ERC counters (payload in CONTINUED_12, CONTINUED_12, CONTINUED_4).
inline constexpr unsigned kMasterInCdEventCount = 0x014;
inline constexpr unsigned kMasterRateControlCdEventCount = 0x016;
}  // namespace evt3

class Evt3Decoder : public detail::RawDecoderBase {
 public:
  using Word = std::uint16_t;
  /// decode() writes only while at least this many output slots are free.
  static constexpr std::size_t kMinOutputSpace = 32;

  /// Events with x >= geometry.width or y >= geometry.height are dropped and counted in
  /// DecodeStats::out_of_bounds, as are events before the first ADDR_Y (no row yet); with an
  /// unknown geometry only the 11-bit field limits apply (a row with the master/slave bit 11 set
  /// is always out of bounds, as in OpenEB's HAL). `time_shift` subtracts
  /// (first TIME_HIGH - 1) << 12 from every timestamp, as Metavision does for files.
  explicit Evt3Decoder(Geometry geometry = {}, bool time_shift = false) noexcept;

  /// Decodes words in order until they are exhausted or fewer than kMinOutputSpace slots of
  /// `out` are free. Sets `words_consumed`; returns the number of events written. Trigger
  /// events are appended to *triggers when it is not null. Never throws on any input.
  std::size_t decode(std::span<const Word> words, std::span<Event> out, std::size_t& words_consumed,
                     std::vector<TriggerEvent>* triggers = nullptr);

  // stats(), has_time_base(), time_shift_us(): detail::RawDecoderBase.

 private:
  // Time: t = (loop << 24 | high << 12 | low) - shift.
  std::uint64_t loop_ = 0;
  std::uint32_t high_ = 0;
  std::uint32_t low_ = 0;
  TimeUs t_ = 0;
  // Row and vector state.
  std::uint32_t y_ = 0xFFF;  // no ADDR_Y seen yet: a slave-tagged row, always out of bounds
  std::uint32_t base_x_ = 0;
  std::uint32_t vector_p_ = 0;
  bool have_base_x_ = false;
  // OTHERS continuation: 0 none expected, 1/2 expecting CONTINUED_12, 3 expecting CONTINUED_4.
  unsigned others_state_ = 0;
  unsigned others_subtype_ = 0;
  std::uint32_t others_payload_ = 0;
  // time_backwards bookkeeping, per run of events sharing one time (see decode()).
  TimeUs last_event_t_;
  bool run_backwards_ = false;
};

class Evt3Encoder : public detail::RawEncoderBase<std::uint16_t> {
 public:
  using Word = std::uint16_t;
  /// Largest trigger channel id the format can carry.
  static constexpr int kMaxTriggerId = 15;

  /// `file` only names the output in error messages.
  explicit Evt3Encoder(Geometry geometry, std::string file = {});

  /// Appends the words of `events` to words(). Events (together with the triggers passed to
  /// encode_trigger) must be in non-decreasing time, with t in [0, kMaxRawEncodeTimeUs), and
  /// inside the geometry; otherwise throws FormatError(file, index of the event in the whole
  /// stream, ...) after having encoded the events before it.
  void encode(EventSpan events);
  /// Appends one EXT_TRIGGER (channel id 0..15) at trigger.t, which must not be earlier than the
  /// last event or trigger; throws FormatError(file, trigger index, ...) otherwise.
  void encode_trigger(const TriggerEvent& trigger);
  /// Emits the pending vector group. Call once after the last event.
  void finish();

  // words() (host-endian values), clear_words(), events_encoded(): detail::RawEncoderBase.

 private:
  Word* advance_time(Word* p, TimeUs t);
  Word* flush_group(Word* p);

  // What a decoder knows after the words written so far (besides the base's started_ and t_).
  std::int64_t high_ = 0;  // t >> 12, including the wrap count
  std::uint32_t low_ = 0;
  std::int32_t y_ = -1;
  // The decoder's vector base is reused only right after a vector (as the sensor does).
  bool base_valid_ = false;
  std::uint32_t base_x_ = 0;
  std::uint32_t vector_p_ = 0;
  detail::EventGroup group_;
};

}  // namespace evlink::io
