// Event types shared by every layer of evlink: file formats, the emulator and the estimator.
//
// The layout of Event is the one of Metavision's EventCD and of the HDF5 /CD/events compound
// (x u16 @0, y u16 @2, p i16 @4, t i64 @8; 16 bytes), so a span of Events can be handed to or
// from those APIs without conversion. Time is always integer microseconds (never double: a
// double cannot hold a µs timestamp of a long recording exactly).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>

namespace evlink {

/// Time in integer microseconds (sensor clock, or since the start of a simulation).
using TimeUs = std::int64_t;

/// One change-detection (CD) event.
struct Event {
  std::uint16_t x = 0;      ///< column, 0 = left (px)
  std::uint16_t y = 0;      ///< row, 0 = top (px)
  std::int16_t p = 0;       ///< polarity: 1 = ON (brighter), 0 = OFF (darker)
  std::int16_t reserved = 0;  ///< padding; always 0 (keeps the struct free of indeterminate bytes)
  TimeUs t = 0;             ///< timestamp (µs)

  friend constexpr bool operator==(const Event&, const Event&) = default;
};
static_assert(sizeof(Event) == 16, "Event must stay a 16-byte POD");
static_assert(std::is_trivially_copyable_v<Event> && std::is_standard_layout_v<Event>);
static_assert(offsetof(Event, x) == 0 && offsetof(Event, y) == 2 && offsetof(Event, p) == 4 &&
              offsetof(Event, t) == 8);

/// Builds an event; polarity given as 0/1 or as a bool.
constexpr Event make_event(TimeUs t, std::uint16_t x, std::uint16_t y, int p) noexcept {
  return Event{x, y, static_cast<std::int16_t>(p != 0 ? 1 : 0), 0, t};
}

/// Signed polarity (+1 ON, -1 OFF), the form the decoder and the trackers integrate.
constexpr int signed_polarity(const Event& e) noexcept { return e.p != 0 ? 1 : -1; }

/// A read-only, time-sorted batch of events (the unit every stage accepts).
using EventSpan = std::span<const Event>;

/// External trigger edge (EVT2/EVT3 EXT_TRIGGER, DAT type 14).
struct TriggerEvent {
  TimeUs t = 0;            ///< timestamp (µs)
  std::int16_t p = 0;      ///< 1 rising edge, 0 falling edge
  std::int16_t id = 0;     ///< trigger channel (0 = EXTTRIG pin)

  friend constexpr bool operator==(const TriggerEvent&, const TriggerEvent&) = default;
};

/// Sensor array size (px).
struct Geometry {
  std::uint16_t width = 0;
  std::uint16_t height = 0;

  [[nodiscard]] constexpr bool contains(std::uint32_t x, std::uint32_t y) const noexcept {
    return x < width && y < height;
  }
  [[nodiscard]] constexpr bool known() const noexcept { return width != 0 && height != 0; }
  friend constexpr bool operator==(const Geometry&, const Geometry&) = default;
};

/// EVK4 / IMX636 array.
inline constexpr Geometry kEvk4Geometry{1280, 720};

/// True when the span's timestamps never decrease (checked once per batch, never per event).
[[nodiscard]] inline bool is_time_sorted(EventSpan events) noexcept {
  for (std::size_t i = 1; i < events.size(); ++i) {
    if (events[i].t < events[i - 1].t) return false;
  }
  return true;
}

}  // namespace evlink
