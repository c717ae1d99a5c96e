// Run viewer: what the receiver saw and did, one image per packet.
//
// render_view() simulates a scenario in memory (make_emulator over a SceneSource), feeds the
// events to the receiver Pipeline, and draws for each packet of [from, to):
//   - the packet's events on a dark background (ON and OFF in two colours), full sensor or a
//     square crop that follows the LED;
//   - the true LED centre and footprint ellipse (green, at the packet end), the tracker's ellipse
//     (red) and the region of interest the spatial filter was given (grey circle);
//   - a text overlay: time, tracker, events in / filtered / region, tracking state and the text
//     decoded so far;
//   - a strip at the bottom with the decoder's signal L(t), its two thresholds, and the bits it
//     recovered under the bits actually sent (a recovered bit that disagrees is drawn in red).
// write_view() sends the frames to a directory (frame_000000.png …) or a video (.mp4: mp4v).
//
// The drawing takes plain data (ViewFrame) so that it can be tested without a simulation; the
// header does not expose OpenCV.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/estimator/ook_decoder.hpp"
#include "evlink/estimator/pipeline.hpp"
#include "evlink/sim/scenario.hpp"
#include "evlink/testbed/plot.hpp"

namespace evlink::testbed {

/// An ellipse in sensor pixels (a circle when the semi-axes are equal).
struct ViewEllipse {
  double x = 0.0, y = 0.0;                    ///< centre (px)
  double semi_major = 1.0, semi_minor = 1.0;  ///< semi-axes (px)
  double theta = 0.0;                         ///< major-axis direction (rad from +x towards +y)
  bool valid = false;                         ///< draw it
};

/// A stretch of constant line level [t0, t1) (µs) in the bit strip.
struct ViewBit {
  double t0_us = 0.0;
  double t1_us = 0.0;
  int value = 0;
};

/// Everything one image shows (sensor coordinates, µs).
struct ViewFrame {
  int sensor_width = 1280;
  int sensor_height = 720;
  TimeUs t_begin = 0;                      ///< packet [t_begin, t_end)
  TimeUs t_end = 0;
  EventSpan events;                        ///< the packet's events
  ViewEllipse truth;                       ///< true footprint at t_end
  bool truth_lit = false;                  ///< the LED is on at t_end
  ViewEllipse estimate;                    ///< the tracker's blob after the packet
  ViewEllipse roi;                         ///< the spatial filter's region (circle)
  std::string tracker;
  std::uint32_t events_in = 0, events_filtered = 0, events_region = 0;
  std::string state;                       ///< "acquiring", "tracking", "lost"
  std::string text;                        ///< decoded so far
  TimeUs strip_begin = 0;                  ///< time span of the bottom strip
  TimeUs strip_end = 0;
  std::span<const estimator::SignalSample> signal;  ///< decoder samples within the strip span
  std::vector<ViewBit> true_bits;          ///< line level sent
  std::vector<ViewBit> decoded_bits;       ///< frame bits recovered
};

/// How frames are laid out.
struct ViewStyle {
  double scale = 1.0;        ///< output px per sensor px, (0, 8]
  int crop_px = 0;           ///< 0: the full sensor; else a crop_px square around the true LED (px)
  int strip_height_px = 150; ///< height of the decoder strip (output px), [60, 1000]

  void validate() const;
};

/// Output size of a frame for a sensor (width, height; both even, for video encoders).
[[nodiscard]] std::pair<int, int> view_frame_size(const ViewStyle& style, int sensor_width, int sensor_height);
/// Where sensor position (x, y) lands in the frame image (output px).
[[nodiscard]] std::pair<double, double> view_pixel(const ViewStyle& style, const ViewFrame& frame, double x, double y);

/// Colours (BGR) of the drawing, for tests.
struct ViewColours {
  static constexpr std::array<std::uint8_t, 3> kBackground{24, 24, 24};
  static constexpr std::array<std::uint8_t, 3> kOn{60, 220, 255};      ///< amber
  static constexpr std::array<std::uint8_t, 3> kOff{255, 140, 40};     ///< blue
  static constexpr std::array<std::uint8_t, 3> kTruth{80, 230, 80};    ///< green
  static constexpr std::array<std::uint8_t, 3> kEstimate{60, 60, 255}; ///< red
  static constexpr std::array<std::uint8_t, 3> kRoi{170, 170, 170};
};

/// Draws one frame. Throws ConfigError for a bad style.
[[nodiscard]] Image render_view_frame(const ViewFrame& frame, const ViewStyle& style);

struct ViewOptions {
  std::optional<estimator::TrackerKind> tracker;  ///< default: the scenario's estimator.tracker
  TimeUs from_us = 0;                             ///< first packet shown ends after this (µs)
  TimeUs to_us = -1;                              ///< last packet shown starts before this; -1: the end
  ViewStyle style{};
  double fps = 25.0;                              ///< video frame rate (frames/s), (0, 240]

  void validate() const;
};

struct ViewSummary {
  std::size_t frames = 0;
  int width = 0, height = 0;      ///< frame size (px)
  TimeUs from_us = 0, to_us = 0;  ///< time span shown
  std::uint64_t events = 0;       ///< events simulated up to to_us
  std::string sent;               ///< transmitter 0's message
  std::string decoded;            ///< what the receiver decoded (whole run up to to_us)
};

/// Receives each frame in time order with the data it was drawn from.
using ViewSink = std::function<void(const ViewFrame&, const Image&)>;

/// Simulates, estimates and draws (see the header comment). Throws ConfigError (options, or a
/// scenario without transmitters), and whatever the simulation throws.
ViewSummary render_view(const sim::Scenario& scenario, const ViewOptions& options, const ViewSink& sink);

/// render_view into `output`: a path ending in .mp4 is a video (cv::VideoWriter, mp4v), written
/// under a temporary name and renamed; anything else is a directory that receives
/// frame_000000.png, … (earlier frame_*.png files there are removed first). Throws IoError when
/// the video writer cannot be opened (naming the codec and file) or a file cannot be written.
ViewSummary write_view(const sim::Scenario& scenario, const ViewOptions& options, const std::filesystem::path& output);

}  // namespace evlink::testbed
