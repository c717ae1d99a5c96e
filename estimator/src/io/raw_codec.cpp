#include "evlink/io/detail/raw_codec.hpp"

#include "evlink/core/error.hpp"
#include "raw_words.hpp"

namespace evlink::io::detail {

RawDecoderBase::RawDecoderBase(Geometry geometry, bool time_shift) noexcept
    : x_limit_(coordinate_limit(geometry.width)),
      y_limit_(coordinate_limit(geometry.height)),
      time_shift_enabled_(time_shift) {}

void check_encoder_geometry(Geometry geometry, const char* format) {
  if (!geometry.known() || geometry.width > kCoordinateLimit || geometry.height > kCoordinateLimit) {
    throw Error(std::string(format) + " encoder: geometry " + std::to_string(geometry.width) + "x" +
                std::to_string(geometry.height) + " must be known and at most 2048x2048");
  }
}

// Encoders report triggers by their index too, with the same offset kind as events.
void throw_encode_error(const std::string& file, std::uint64_t index, const std::string& what) {
  throw FormatError(file, index, what, OffsetKind::kEvent);
}

std::string outside_geometry_message(std::uint32_t x, std::uint32_t y, Geometry geometry) {
  return "event (" + std::to_string(x) + "," + std::to_string(y) + ") outside the " +
         std::to_string(geometry.width) + "x" + std::to_string(geometry.height) + " geometry";
}

std::string event_time_message(TimeUs t, TimeUs previous, bool earlier) {
  if (earlier) {
    return "event time " + std::to_string(t) + " us is earlier than the previous " + std::to_string(previous) + " us";
  }
  return "event time " + std::to_string(t) + " us outside [0, 2^40) us";
}

std::string trigger_message(const TriggerEvent& trigger, int max_id) {
  if (trigger.id < 0 || trigger.id > max_id) {
    return "trigger channel id " + std::to_string(trigger.id) + " outside 0.." + std::to_string(max_id);
  }
  return "trigger time " + std::to_string(trigger.t) + " us is out of order or outside [0, 2^40) us";
}

}  // namespace evlink::io::detail
