// A small line-chart drawer for reports: axes, "nice" ticks, axis labels, a title, a legend and
// several series, drawn with OpenCV into an 8-bit BGR image and written as PNG.
//
// The header keeps OpenCV out of the testbed's interface (callers and tests see plain bytes), so
// the library can link OpenCV privately. Images are row-major BGR, 3 bytes per pixel.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "evlink/testbed/files.hpp"

namespace evlink::testbed {

/// An 8-bit BGR image, row-major (bgr.size() == width * height * 3).
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> bgr;

  /// Pixel (x, y) as {b, g, r}; x in [0, width), y in [0, height).
  [[nodiscard]] const std::uint8_t* at(int x, int y) const { return bgr.data() + 3 * (static_cast<std::size_t>(y) * width + x); }
};

/// Encodes an image as PNG and writes it atomically. Throws IoError (or ConfigError for an
/// empty or inconsistent image).
void write_png(const Image& image, const std::filesystem::path& path);

/// Decodes an image file (PNG, JPEG, ...) with OpenCV into BGR. Throws IoError when the file
/// cannot be read or decoded.
[[nodiscard]] Image read_image(const std::filesystem::path& path);

/// One line of a chart. Points with a non-finite coordinate are skipped and break the line.
struct PlotSeries {
  std::string label;       ///< legend text (no legend entry when empty)
  std::vector<double> x;
  std::vector<double> y;   ///< same length as x
  bool dashed = false;     ///< dashed line (e.g. p99 beside a solid p50)
  int colour = -1;         ///< palette index; -1 = the series' position in the chart
};

class LineChart {
 public:
  struct Config {
    int width_px = 800;            ///< image width (px), [240, 4096]
    int height_px = 500;           ///< image height (px), [180, 4096]
    std::string title;
    std::string x_label;
    std::string y_label;
    bool log_x = false;            ///< logarithmic x axis (all x must then be > 0)
    bool log_y = false;            ///< logarithmic y axis (all y must then be > 0)
    /// Fixed y range when y_min < y_max (e.g. [0, 1] for accuracies); otherwise from the data.
    double y_min = 0.0;
    double y_max = 0.0;

    void validate() const;
  };

  /// Validates the configuration (ConfigError naming the field and unit).
  explicit LineChart(Config config);

  /// Adds a series; throws ConfigError when x and y differ in length, or when a log axis gets a
  /// value ≤ 0.
  void add(PlotSeries series);
  [[nodiscard]] std::size_t series_count() const noexcept { return series_.size(); }

  /// Draws the chart. With no finite point the axes are drawn with a "no data" note.
  [[nodiscard]] Image render() const;
  /// render() + write_png().
  void write_png(const std::filesystem::path& path) const;

  /// The BGR colour of palette index i (the legend's colours, for tests).
  [[nodiscard]] static std::array<std::uint8_t, 3> palette(int i) noexcept;

 private:
  Config config_;
  std::vector<PlotSeries> series_;
};

/// Tick positions for [lo, hi]: multiples of 1, 2 or 5 × 10^k giving about `target` ticks
/// (linear), or the decades and their 2× and 5× multiples (log, lo > 0). Exposed for tests.
[[nodiscard]] std::vector<double> nice_ticks(double lo, double hi, int target, bool log_scale);

}  // namespace evlink::testbed
