// Texture loading and image writing (OpenCV); conventions in image_io.hpp.
#include "evlink/render/image_io.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "evlink/core/error.hpp"

namespace evlink::render {
namespace {

double srgb_to_linear(double c) noexcept { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

}  // namespace

std::shared_ptr<const Texture> load_texture(const std::filesystem::path& path) {
  const cv::Mat img = cv::imread(path.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (img.empty()) throw IoError("cannot read image " + path.string());
  cv::Mat grey;
  if (img.channels() == 3) {
    cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  } else if (img.channels() == 4) {
    cv::cvtColor(img, grey, cv::COLOR_BGRA2GRAY);
  } else {
    grey = img;
  }
  auto tex = std::make_shared<Texture>();
  tex->width = grey.cols;
  tex->height = grey.rows;
  tex->reflectance.resize(static_cast<std::size_t>(grey.cols) * static_cast<std::size_t>(grey.rows));
  std::vector<float> lut(256);
  for (int i = 0; i < 256; ++i) lut[static_cast<std::size_t>(i)] = static_cast<float>(srgb_to_linear(i / 255.0));
  for (int r = 0; r < grey.rows; ++r) {
    for (int c = 0; c < grey.cols; ++c) {
      float v = 0.0f;
      switch (grey.depth()) {
        case CV_8U: v = lut[grey.at<std::uint8_t>(r, c)]; break;
        case CV_16U: v = static_cast<float>(grey.at<std::uint16_t>(r, c) / 65535.0); break;
        case CV_32F: v = grey.at<float>(r, c); break;
        default: throw IoError("unsupported image depth in " + path.string());
      }
      tex->reflectance[static_cast<std::size_t>(r) * static_cast<std::size_t>(grey.cols) + static_cast<std::size_t>(c)] =
          std::clamp(v, 0.0f, 1.0f);
    }
  }
  return tex;
}

void write_image(const std::filesystem::path& path, int width, int height, std::span<const float> lux, ToneMap tone) {
  if (width <= 0 || height <= 0 || lux.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
    throw IoError("write_image: size mismatch for " + path.string());
  }
  const std::string ext = path.extension().string();
  bool ok = false;
  if (ext == ".tif" || ext == ".tiff") {
    cv::Mat m(height, width, CV_32F);
    std::copy(lux.begin(), lux.end(), m.ptr<float>(0));
    ok = cv::imwrite(path.string(), m);
  } else {
    std::vector<float> sorted(lux.begin(), lux.end());
    const auto pct = [&](double p) {
      const auto k = static_cast<std::size_t>(std::clamp(p, 0.0, 1.0) * static_cast<double>(sorted.size() - 1));
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
      return static_cast<double>(sorted[k]);
    };
    const double vmax = std::max(1e-12, static_cast<double>(*std::max_element(lux.begin(), lux.end())));
    double lo = 0.0;
    double hi = 1.0;
    if (tone == ToneMap::kLog) {
      lo = std::log10(std::max(1e-9, pct(0.01))) - 0.3;
      hi = std::max(lo + 1e-3, std::log10(vmax));
    } else {
      hi = std::max(1e-12, pct(0.995));
    }
    cv::Mat m(height, width, CV_8U);
    for (int r = 0; r < height; ++r) {
      for (int c = 0; c < width; ++c) {
        const double e = lux[static_cast<std::size_t>(r) * static_cast<std::size_t>(width) + static_cast<std::size_t>(c)];
        double v = tone == ToneMap::kLog ? (std::log10(std::max(e, 1e-12)) - lo) / (hi - lo) : e / hi;
        v = std::pow(std::clamp(v, 0.0, 1.0), 1.0 / 2.2);
        m.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(std::lround(255.0 * v));
      }
    }
    ok = cv::imwrite(path.string(), m);
  }
  if (!ok) throw IoError("cannot write image " + path.string());
}

}  // namespace evlink::render
