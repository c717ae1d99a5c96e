// Frames from a video file or an image directory (video_frames.hpp), decoded with OpenCV.
#include "evlink/testbed/video_frames.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "evlink/core/error.hpp"

namespace evlink::testbed {

namespace {

// Grey, then DN → lux through a lookup table for 8- and 16-bit data.
class Converter {
 public:
  explicit Converter(const FrameInputConfig& c) : config_(c) {
    lut8_.resize(256);
    for (int i = 0; i < 256; ++i) lut8_[i] = to_lux(i / 255.0);
  }

  void convert(const cv::Mat& in, std::vector<float>& lux, const std::string& what) {
    cv::Mat grey;
    if (in.channels() == 3) {
      cv::cvtColor(in, grey, cv::COLOR_BGR2GRAY);
    } else if (in.channels() == 4) {
      cv::cvtColor(in, grey, cv::COLOR_BGRA2GRAY);
    } else if (in.channels() == 1) {
      grey = in;
    } else {
      throw IoError(what + ": unsupported channel count " + std::to_string(in.channels()));
    }
    lux.resize(grey.total());
    std::size_t k = 0;
    for (int y = 0; y < grey.rows; ++y) {
      if (grey.depth() == CV_8U) {
        const auto* row = grey.ptr<std::uint8_t>(y);
        for (int x = 0; x < grey.cols; ++x) lux[k++] = lut8_[row[x]];
      } else if (grey.depth() == CV_16U) {
        const auto* row = grey.ptr<std::uint16_t>(y);
        for (int x = 0; x < grey.cols; ++x) lux[k++] = to_lux(row[x] / 65535.0);
      } else if (grey.depth() == CV_32F) {
        const auto* row = grey.ptr<float>(y);
        for (int x = 0; x < grey.cols; ++x) lux[k++] = to_lux(std::clamp(static_cast<double>(row[x]), 0.0, 1.0));
      } else {
        throw IoError(what + ": unsupported pixel depth (8-bit, 16-bit or float images)");
      }
    }
  }

 private:
  [[nodiscard]] float to_lux(double v) const {
    return static_cast<float>(config_.full_scale_lux * std::pow(v, config_.gamma));
  }
  FrameInputConfig config_;
  std::vector<float> lut8_;
};

Geometry geometry_of(const cv::Mat& m, const std::string& what) {
  if (m.cols <= 0 || m.rows <= 0 || m.cols > 65535 || m.rows > 65535) {
    throw IoError(what + ": frame size " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                  " is not in 1..65535 px");
  }
  return Geometry{static_cast<std::uint16_t>(m.cols), static_cast<std::uint16_t>(m.rows)};
}

class VideoReader final : public FrameReader {
 public:
  VideoReader(const std::filesystem::path& path, const FrameInputConfig& config)
      : path_(path.string()), config_(config), convert_(config) {
    if (!std::filesystem::exists(path)) throw IoError(path_ + ": no such file");
    if (!cap_.open(path_)) throw IoError(path_ + ": OpenCV cannot open this video");
    fps_ = config.fps > 0.0 ? config.fps : cap_.get(cv::CAP_PROP_FPS);
    if (!(fps_ > 0.0) || !std::isfinite(fps_)) throw ConfigError("--fps", "the video does not say its frame rate: give --fps (Hz)");
    if (!cap_.read(first_) || first_.empty()) throw IoError(path_ + ": no frame could be decoded");
    geometry_ = geometry_of(first_, path_);
  }
  [[nodiscard]] Geometry geometry() const override { return geometry_; }
  [[nodiscard]] double fps() const override { return fps_; }
  [[nodiscard]] std::uint64_t delivered() const override { return count_; }
  bool next(std::vector<float>& lux, double& t_us) override {
    if (config_.max_frames > 0 && count_ >= config_.max_frames) return false;
    cv::Mat frame;
    if (count_ == 0) {
      frame = first_;
    } else if (!cap_.read(frame) || frame.empty()) {
      return false;
    }
    const std::string what = path_ + " frame " + std::to_string(count_);
    if (frame.cols != geometry_.width || frame.rows != geometry_.height) throw IoError(what + ": frame size changed");
    convert_.convert(frame, lux, what);
    t_us = static_cast<double>(count_) * 1e6 / fps_;
    ++count_;
    return true;
  }

 private:
  std::string path_;
  FrameInputConfig config_;
  Converter convert_;
  cv::VideoCapture cap_;
  cv::Mat first_;
  Geometry geometry_{};
  double fps_ = 0.0;
  std::uint64_t count_ = 0;
};

class DirectoryReader final : public FrameReader {
 public:
  DirectoryReader(const std::filesystem::path& dir, const FrameInputConfig& config)
      : config_(config), convert_(config) {
    if (!std::filesystem::is_directory(dir)) throw IoError(dir.string() + ": not a directory");
    if (!(config.fps > 0.0)) throw ConfigError("--fps", "a frame directory needs its frame rate (Hz)");
    static const std::array<std::string, 9> exts = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".pgm", ".ppm", ".exr"};
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      if (!entry.is_regular_file()) continue;
      std::string ext = entry.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      if (std::find(exts.begin(), exts.end(), ext) != exts.end()) files_.push_back(entry.path());
    }
    std::sort(files_.begin(), files_.end());
    if (files_.empty()) throw IoError(dir.string() + ": no image files (.png .jpg .tif .bmp .pgm …)");
    geometry_ = geometry_of(load(0), files_[0].string());
  }
  [[nodiscard]] Geometry geometry() const override { return geometry_; }
  [[nodiscard]] double fps() const override { return config_.fps; }
  [[nodiscard]] std::uint64_t delivered() const override { return count_; }
  bool next(std::vector<float>& lux, double& t_us) override {
    if (count_ >= files_.size() || (config_.max_frames > 0 && count_ >= config_.max_frames)) return false;
    const cv::Mat m = load(count_);
    const std::string what = files_[count_].string();
    if (m.cols != geometry_.width || m.rows != geometry_.height) throw IoError(what + ": frame size differs from the first frame");
    convert_.convert(m, lux, what);
    t_us = static_cast<double>(count_) * 1e6 / config_.fps;
    ++count_;
    return true;
  }

 private:
  [[nodiscard]] cv::Mat load(std::size_t i) const {
    cv::Mat m = cv::imread(files_[i].string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    if (m.empty()) throw IoError(files_[i].string() + ": cannot decode this image");
    return m;
  }
  FrameInputConfig config_;
  Converter convert_;
  std::vector<std::filesystem::path> files_;
  Geometry geometry_{};
  std::uint64_t count_ = 0;
};

}  // namespace

void FrameInputConfig::validate() const {
  if (!(fps >= 0.0) || fps > 1e7) throw ConfigError("fps", "must be in [0, 1e7] Hz (0 = from the video)");
  if (!(full_scale_lux > 0.0) || full_scale_lux > 1e7) throw ConfigError("full_scale_lux", "must be in (0, 1e7] lux");
  if (!(gamma > 0.0) || gamma > 5.0) throw ConfigError("gamma", "must be in (0, 5] (dimensionless)");
}

std::unique_ptr<FrameReader> FrameReader::open_video(const std::filesystem::path& path, const FrameInputConfig& config) {
  config.validate();
  return std::make_unique<VideoReader>(path, config);
}

std::unique_ptr<FrameReader> FrameReader::open_directory(const std::filesystem::path& dir, const FrameInputConfig& config) {
  config.validate();
  return std::make_unique<DirectoryReader>(dir, config);
}

}  // namespace evlink::testbed
