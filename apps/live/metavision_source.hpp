// Live EVK4 source: pulls the raw EVT 3.0 byte buffers of a Prophesee camera through OpenEB's HAL
// and decodes them with evlink's own Evt3Decoder, the one used for files, so that a live run and a
// recording of it give the same events. Built only when OpenEB's MetavisionHAL is found
// (EVLINK_WITH_METAVISION; see docs/live-camera.md).
#pragma once

#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "evlink/core/event.hpp"
#include "evlink/io/event_stream.hpp"

namespace evlink::live {

struct LiveConfig {
  std::string serial;                         ///< camera serial; empty = first camera found
  std::string bias_file;                      ///< Prophesee bias file (`<value> % <name>` lines); empty = keep
  std::optional<std::array<int, 4>> roi;      ///< hardware region of interest {x, y, width, height} (px)
};

/// Receives each decoded buffer: CD events in stream order and the trigger edges met in it.
using LiveSink = std::function<void(EventSpan events, std::span<const TriggerEvent> triggers)>;

class MetavisionSource {
 public:
  /// Opens the camera and applies the biases and the ROI. Throws IoError when no camera opens,
  /// ConfigError for an unreadable bias file or an ROI outside the array.
  explicit MetavisionSource(const LiveConfig& config);
  ~MetavisionSource();
  MetavisionSource(const MetavisionSource&) = delete;
  MetavisionSource& operator=(const MetavisionSource&) = delete;

  [[nodiscard]] Geometry geometry() const noexcept;
  /// Streams until `stop` becomes true or the device ends the stream; calls `sink` once per raw
  /// buffer, from the calling thread.
  void run(const LiveSink& sink, const std::atomic<bool>& stop);
  /// The decoder's counted recoveries so far.
  [[nodiscard]] const io::DecodeStats& stats() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace evlink::live
