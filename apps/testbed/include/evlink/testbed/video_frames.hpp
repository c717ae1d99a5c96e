// Frames from a video file or an image directory, as irradiance for the video emulator
// (sim/emulator/video_emulator.hpp). OpenCV decodes; nothing of it shows in this header.
//
//   lux = full_scale_lux · (DN / DN_max)^gamma
// after converting colour to grey (luma of the encoded values). gamma = 2.2 undoes the usual
// display encoding of 8-bit video (v2e works on log DN directly; linearising first is what makes
// the ON/OFF contrasts those of the scene); use gamma = 1 for linear data (16-bit raw frames).
// full_scale_lux is the sensor irradiance of a white pixel (1000 lux ≈ a bright indoor scene at
// f/2.8; 20,000 lux ≈ daylight).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "evlink/core/event.hpp"

namespace evlink::testbed {

struct FrameInputConfig {
  double fps = 0.0;                ///< frames per second; 0 = the video's own rate (required for a directory)
  double full_scale_lux = 1000.0;  ///< irradiance of a white pixel (lux), > 0
  double gamma = 2.2;              ///< DN → linear exponent, (0, 5]
  std::uint64_t max_frames = 0;    ///< stop after this many frames; 0 = all

  void validate() const;
};

class FrameReader {
 public:
  /// A video file (anything OpenCV's video I/O decodes). Throws IoError / ConfigError.
  [[nodiscard]] static std::unique_ptr<FrameReader> open_video(const std::filesystem::path& path,
                                                               const FrameInputConfig& config);
  /// A directory of images (.png .jpg .jpeg .tif .tiff .bmp .pgm .ppm), in name order; config.fps
  /// is required. Throws IoError / ConfigError.
  [[nodiscard]] static std::unique_ptr<FrameReader> open_directory(const std::filesystem::path& dir,
                                                                   const FrameInputConfig& config);
  virtual ~FrameReader() = default;

  [[nodiscard]] virtual Geometry geometry() const = 0;
  [[nodiscard]] virtual double fps() const = 0;
  /// The next frame as lux (width·height values, row-major) and its time k·1e6/fps (µs);
  /// false after the last frame. Throws IoError (unreadable frame, size change).
  virtual bool next(std::vector<float>& lux, double& t_us) = 0;
  /// Frames delivered so far.
  [[nodiscard]] virtual std::uint64_t delivered() const = 0;
};

}  // namespace evlink::testbed
