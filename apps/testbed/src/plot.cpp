// Line charts with OpenCV (plot.hpp).
#include "evlink/testbed/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <system_error>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "evlink/core/error.hpp"

namespace evlink::testbed {

void write_png(const Image& image, const std::filesystem::path& path) {
  require(image.width > 0 && image.height > 0, "image", "width and height must be > 0 (px)");
  require(image.bgr.size() == static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3,
          "image", "bgr must hold width * height * 3 bytes");
  // cv::Mat over the caller's bytes: imencode only reads them.
  const cv::Mat mat(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.bgr.data()));
  std::vector<std::uint8_t> png;
  // Strongest deflate: charts are written once and kept (reports, docs), so size beats time.
  const std::vector<int> params{cv::IMWRITE_PNG_COMPRESSION, 9};
  if (!cv::imencode(".png", mat, png, params)) throw IoError(path.string() + ": PNG encoding failed");
  write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

Image read_image(const std::filesystem::path& path) {
  // Checked first: imread reports a missing file only as a warning on stderr.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw IoError(path.string() + ": no such file");
  const cv::Mat mat = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (mat.empty()) throw IoError(path.string() + ": cannot read or decode image");
  Image img;
  img.width = mat.cols;
  img.height = mat.rows;
  img.bgr.resize(static_cast<std::size_t>(mat.cols) * static_cast<std::size_t>(mat.rows) * 3);
  for (int y = 0; y < mat.rows; ++y) {
    std::copy_n(mat.ptr<std::uint8_t>(y), static_cast<std::size_t>(mat.cols) * 3,
                img.bgr.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(mat.cols) * 3);
  }
  return img;
}

// ---------------------------------------------------------------------------------- ticks

std::vector<double> nice_ticks(double lo, double hi, int target, bool log_scale) {
  std::vector<double> ticks;
  if (!(std::isfinite(lo) && std::isfinite(hi)) || hi < lo || target < 1) return ticks;
  if (log_scale) {
    if (lo <= 0) return ticks;
    const int d0 = static_cast<int>(std::floor(std::log10(lo) + 1e-9));
    const int d1 = static_cast<int>(std::ceil(std::log10(hi) - 1e-9));
    // Few decades: 1-2-5 steps keep several labels on the axis; many: decades only.
    const bool fine = std::log10(hi / lo) <= 2.5;
    for (int d = d0; d <= d1; ++d) {
      for (const double m : {1.0, 2.0, 5.0}) {
        if (!fine && m != 1.0) continue;
        const double v = m * std::pow(10.0, d);
        if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) ticks.push_back(v);
      }
    }
    return ticks;
  }
  if (hi == lo) return {lo};
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  const double step = (norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0) * mag;
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + step * 1e-9; k += 1.0) {
    const double v = k * step;
    ticks.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  }
  return ticks;
}

// ---------------------------------------------------------------------------------- chart

void LineChart::Config::validate() const {
  require(width_px >= 240 && width_px <= 4096, "width_px", "must be in [240, 4096] (px)");
  require(height_px >= 180 && height_px <= 4096, "height_px", "must be in [180, 4096] (px)");
  require(std::isfinite(y_min) && std::isfinite(y_max), "y_min", "y_min and y_max must be finite (y units)");
  require(!(log_y && y_min < y_max && y_min <= 0), "y_min", "must be > 0 on a log y axis (y units)");
}

LineChart::LineChart(Config config) : config_(std::move(config)) { config_.validate(); }

void LineChart::add(PlotSeries series) {
  require(series.x.size() == series.y.size(), "series", "'" + series.label + "': x and y differ in length");
  for (std::size_t i = 0; i < series.x.size(); ++i) {
    require(!(config_.log_x && series.x[i] <= 0), "series",
            "'" + series.label + "': x must be > 0 on a log x axis");
    require(!(config_.log_y && series.y[i] <= 0), "series",
            "'" + series.label + "': y must be > 0 on a log y axis");
  }
  series_.push_back(std::move(series));
}

std::array<std::uint8_t, 3> LineChart::palette(int i) noexcept {
  // Ten well-separated hues (BGR), readable on white and for most colour-blind readers.
  static constexpr std::array<std::array<std::uint8_t, 3>, 10> kColours = {{
      {180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214}, {189, 103, 148},
      {75, 86, 140}, {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23},
  }};
  const int n = static_cast<int>(kColours.size());
  return kColours[static_cast<std::size_t>(((i % n) + n) % n)];
}

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickScale = 0.42;
constexpr double kLabelScale = 0.5;
constexpr double kTitleScale = 0.6;

// Hershey fonts draw ASCII only: µ becomes u, other non-ASCII bytes '?'.
std::string ascii(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      out += static_cast<char>(c);
    } else if (c == 0xC2 && i + 1 < s.size() && static_cast<unsigned char>(s[i + 1]) == 0xB5) {
      out += 'u';
      ++i;
    } else if ((c & 0xC0) != 0x80) {
      out += '?';
    }
  }
  return out;
}

std::string tick_text(double v) {
  char buf[32];
  // Whole numbers below 10^7 in full (10000, not 1e+04): bit rates and speeds read that way.
  if (std::abs(v) < 1e7 && v == std::round(v)) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.4g", v);
  }
  return buf;
}

cv::Size text_size(const std::string& s, double scale, int* baseline = nullptr) {
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, kFont, scale, 1, &base);
  if (baseline != nullptr) *baseline = base;
  return sz;
}

cv::Scalar bgr(const std::array<std::uint8_t, 3>& c) { return cv::Scalar(c[0], c[1], c[2]); }

void dashed_line(cv::Mat& img, cv::Point2d a, cv::Point2d b, const cv::Scalar& colour, int thickness) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  constexpr double kDash = 8.0, kGap = 5.0;
  for (double s = 0; s < len; s += kDash + kGap) {
    const double e = std::min(len, s + kDash);
    const cv::Point2d p = a + (b - a) * (s / len);
    const cv::Point2d q = a + (b - a) * (e / len);
    cv::line(img, cv::Point(cvRound(p.x), cvRound(p.y)), cv::Point(cvRound(q.x), cvRound(q.y)), colour, thickness,
             cv::LINE_AA);
  }
}

struct Axis {
  double lo = 0, hi = 1;  // in plot coordinates (log10 when log)
  bool log = false;
  [[nodiscard]] double to_plot(double v) const { return log ? std::log10(v) : v; }
};

// Data range → axis range (padded, or widened to the ticks) and its ticks.
Axis make_axis(double lo, double hi, bool log, double fixed_lo, double fixed_hi, std::vector<double>& ticks) {
  Axis a;
  a.log = log;
  if (fixed_lo < fixed_hi) {
    lo = fixed_lo;
    hi = fixed_hi;
  } else if (!(lo <= hi)) {
    lo = log ? 1.0 : 0.0;
    hi = log ? 10.0 : 1.0;
  } else if (lo == hi) {
    // One value: centre it in a small interval so the point is visible.
    if (log) {
      lo /= 2;
      hi *= 2;
    } else {
      const double pad = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
      lo -= pad;
      hi += pad;
    }
  } else if (!log) {
    const double pad = (hi - lo) * 0.05;
    lo -= pad;
    hi += pad;
  } else {
    lo /= 1.15;
    hi *= 1.15;
  }
  ticks = nice_ticks(lo, hi, 6, log);
  if (log && ticks.size() < 2) {
    // Within one 1-2-5 gap: fall back to linear ticks inside the range.
    ticks = nice_ticks(lo, hi, 4, false);
    std::erase_if(ticks, [](double v) { return v <= 0; });
  }
  a.lo = a.to_plot(lo);
  a.hi = a.to_plot(hi);
  return a;
}

}  // namespace

Image LineChart::render() const {
  const int w = config_.width_px, h = config_.height_px;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));

  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo;
  double ylo = xlo, yhi = -xlo;
  std::size_t points = 0;
  for (const PlotSeries& s : series_) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      xlo = std::min(xlo, s.x[i]);
      xhi = std::max(xhi, s.x[i]);
      ylo = std::min(ylo, s.y[i]);
      yhi = std::max(yhi, s.y[i]);
      ++points;
    }
  }
  std::vector<double> xticks, yticks;
  const Axis ax = make_axis(xlo, xhi, config_.log_x, 0.0, 0.0, xticks);
  const Axis ay = make_axis(ylo, yhi, config_.log_y, config_.y_min, config_.y_max, yticks);

  // Margins from the sizes of the texts around the plot area.
  int ytick_w = 0;
  for (const double v : yticks) ytick_w = std::max(ytick_w, text_size(tick_text(v), kTickScale).width);
  const std::string title = ascii(config_.title), xlab = ascii(config_.x_label), ylab = ascii(config_.y_label);
  const int label_h = text_size("Ag", kLabelScale).height + 6;
  const int tick_h = text_size("0", kTickScale).height;
  const int left = 10 + (ylab.empty() ? 0 : label_h + 6) + ytick_w + 8;
  const int right = 24;
  const int top = title.empty() ? 16 : text_size(title, kTitleScale).height + 22;
  const int bottom = 10 + tick_h + 10 + (xlab.empty() ? 0 : label_h + 4);
  const cv::Rect area(left, top, std::max(40, w - left - right), std::max(40, h - top - bottom));

  auto px = [&](double x) { return area.x + (ax.to_plot(x) - ax.lo) / (ax.hi - ax.lo) * area.width; };
  auto py = [&](double y) { return area.y + area.height - (ay.to_plot(y) - ay.lo) / (ay.hi - ay.lo) * area.height; };

  // Grid and ticks.
  const cv::Scalar grid(228, 228, 228), axis_colour(40, 40, 40), text_colour(30, 30, 30);
  for (const double v : xticks) {
    const int x = cvRound(px(v));
    if (x < area.x - 1 || x > area.x + area.width + 1) continue;
    cv::line(img, {x, area.y}, {x, area.y + area.height}, grid, 1);
    cv::line(img, {x, area.y + area.height}, {x, area.y + area.height + 4}, axis_colour, 1);
    const std::string t = tick_text(v);
    const cv::Size sz = text_size(t, kTickScale);
    cv::putText(img, t, {x - sz.width / 2, area.y + area.height + 8 + sz.height}, kFont, kTickScale, text_colour, 1,
                cv::LINE_AA);
  }
  for (const double v : yticks) {
    const int y = cvRound(py(v));
    if (y < area.y - 1 || y > area.y + area.height + 1) continue;
    cv::line(img, {area.x, y}, {area.x + area.width, y}, grid, 1);
    cv::line(img, {area.x - 4, y}, {area.x, y}, axis_colour, 1);
    const std::string t = tick_text(v);
    const cv::Size sz = text_size(t, kTickScale);
    cv::putText(img, t, {area.x - 8 - sz.width, y + sz.height / 2}, kFont, kTickScale, text_colour, 1, cv::LINE_AA);
  }
  cv::rectangle(img, area, axis_colour, 1);

  // Title and axis labels (the y label rotated a quarter turn).
  if (!title.empty()) {
    const cv::Size sz = text_size(title, kTitleScale);
    cv::putText(img, title, {std::max(4, (w - sz.width) / 2), 8 + sz.height}, kFont, kTitleScale, text_colour, 1,
                cv::LINE_AA);
  }
  if (!xlab.empty()) {
    const cv::Size sz = text_size(xlab, kLabelScale);
    cv::putText(img, xlab, {area.x + std::max(0, (area.width - sz.width) / 2), h - 10}, kFont, kLabelScale,
                text_colour, 1, cv::LINE_AA);
  }
  if (!ylab.empty()) {
    int base = 0;
    const cv::Size sz = text_size(ylab, kLabelScale, &base);
    cv::Mat strip(sz.height + base + 4, sz.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(strip, ylab, {2, sz.height + 2}, kFont, kLabelScale, text_colour, 1, cv::LINE_AA);
    cv::Mat rotated;
    cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int y0 = std::max(0, area.y + (area.height - rotated.rows) / 2);
    const int rows = std::min(rotated.rows, h - y0);
    const int cols = std::min(rotated.cols, w - 8);
    rotated(cv::Rect(0, 0, cols, rows)).copyTo(img(cv::Rect(8, y0, cols, rows)));
  }

  // Series, clipped to the plot area.
  cv::Mat plot = img(area);
  const cv::Point2d origin(area.x, area.y);
  for (std::size_t k = 0; k < series_.size(); ++k) {
    const PlotSeries& s = series_[k];
    const cv::Scalar colour = bgr(palette(s.colour >= 0 ? s.colour : static_cast<int>(k)));
    bool have_prev = false;
    cv::Point2d prev;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        have_prev = false;
        continue;
      }
      const cv::Point2d p = cv::Point2d(px(s.x[i]), py(s.y[i])) - origin;
      if (have_prev) {
        if (s.dashed) {
          dashed_line(plot, prev, p, colour, 2);
        } else {
          cv::line(plot, cv::Point(cvRound(prev.x), cvRound(prev.y)), cv::Point(cvRound(p.x), cvRound(p.y)), colour, 2,
                   cv::LINE_AA);
        }
      }
      cv::circle(plot, cv::Point(cvRound(p.x), cvRound(p.y)), 4, colour, s.dashed ? 1 : cv::FILLED, cv::LINE_AA);
      prev = p;
      have_prev = true;
    }
  }
  if (points == 0) {
    const std::string note = "no data";
    const cv::Size sz = text_size(note, kLabelScale);
    cv::putText(img, note, {area.x + (area.width - sz.width) / 2, area.y + (area.height + sz.height) / 2}, kFont,
                kLabelScale, cv::Scalar(120, 120, 120), 1, cv::LINE_AA);
  }

  // Legend: top right inside the plot area.
  std::vector<std::size_t> entries;
  int legend_w = 0;
  for (std::size_t k = 0; k < series_.size(); ++k) {
    if (series_[k].label.empty()) continue;
    entries.push_back(k);
    legend_w = std::max(legend_w, text_size(ascii(series_[k].label), kTickScale).width);
  }
  if (!entries.empty()) {
    const int row_h = tick_h + 8;
    const int bw = legend_w + 40, bh = static_cast<int>(entries.size()) * row_h + 8;
    // The corner of the plot area that hides the fewest data points (top right on a tie).
    const std::array<cv::Rect, 4> corners = {
        cv::Rect(area.x + area.width - bw - 8, area.y + 8, bw, bh),
        cv::Rect(area.x + 8, area.y + 8, bw, bh),
        cv::Rect(area.x + area.width - bw - 8, area.y + area.height - bh - 8, bw, bh),
        cv::Rect(area.x + 8, area.y + area.height - bh - 8, bw, bh),
    };
    std::array<std::size_t, 4> hidden{};
    for (const PlotSeries& s : series_) {
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        const cv::Point p(cvRound(px(s.x[i])), cvRound(py(s.y[i])));
        for (std::size_t c = 0; c < corners.size(); ++c) {
          // Margin of a marker radius around the box.
          const cv::Rect grown(corners[c].x - 5, corners[c].y - 5, corners[c].width + 10, corners[c].height + 10);
          hidden[c] += grown.contains(p) ? 1 : 0;
        }
      }
    }
    const cv::Rect box = corners[static_cast<std::size_t>(std::min_element(hidden.begin(), hidden.end()) - hidden.begin())];
    cv::rectangle(img, box, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::rectangle(img, box, cv::Scalar(170, 170, 170), 1);
    for (std::size_t r = 0; r < entries.size(); ++r) {
      const PlotSeries& s = series_[entries[r]];
      const cv::Scalar colour = bgr(palette(s.colour >= 0 ? s.colour : static_cast<int>(entries[r])));
      const int y = box.y + 4 + static_cast<int>(r) * row_h + row_h / 2;
      const cv::Point2d a(box.x + 6, y), b(box.x + 28, y);
      if (s.dashed) {
        dashed_line(img, a, b, colour, 2);
      } else {
        cv::line(img, cv::Point(box.x + 6, y), cv::Point(box.x + 28, y), colour, 2, cv::LINE_AA);
      }
      cv::putText(img, ascii(s.label), {box.x + 34, y + tick_h / 2}, kFont, kTickScale, text_colour, 1, cv::LINE_AA);
    }
  }

  Image out;
  out.width = w;
  out.height = h;
  out.bgr.assign(img.data, img.data + static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3);
  return out;
}

void LineChart::write_png(const std::filesystem::path& path) const { testbed::write_png(render(), path); }

}  // namespace evlink::testbed
