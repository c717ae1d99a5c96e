// Dense reference emulator (see dense_emulator.hpp).
#include "evlink/sim/emulator/dense_emulator.hpp"

#include <algorithm>
#include <cmath>

#include "evlink/core/error.hpp"
#include "evlink/sim/emulator/random.hpp"

namespace evlink::sim::emulator {
namespace {

const EmulatorConfig& validated(const EmulatorConfig& c) {
  validate(c);
  return c;
}

std::vector<float> read_background(const IrradianceSource& source) {
  const Geometry g = source.geometry();
  require(g.known(), "source.geometry", "width and height must be > 0 (px)");
  std::vector<float> bg(static_cast<std::size_t>(g.width) * g.height, 0.0F);
  source.background(bg);
  for (float v : bg) require(std::isfinite(v) && v >= 0.0F, "source.background", "irradiance must be finite and ≥ 0 (lux)");
  return bg;
}

}  // namespace

DenseEmulator::DenseEmulator(const EmulatorConfig& config, const IrradianceSource& source, Region region,
                             double step_us)
    : config_(validated(config)),
      source_(source),
      geometry_(source.geometry()),
      region_(region),
      step_us_(step_us),
      steps_per_window_(0),
      background_(read_background(source)),
      model_(config_, geometry_),
      noise_(config_.pixel, geometry_, background_),
      output_(config_.sensor, config_.window_us) {
  require(region.width > 0 && region.height > 0 && region.x0 + region.width <= geometry_.width &&
              region.y0 + region.height <= geometry_.height,
          "region", "must be non-empty and inside the array (px)");
  require(std::isfinite(step_us) && step_us > 0.0, "step_us", "must be finite and > 0 (µs)");
  const double n = static_cast<double>(config_.window_us) / step_us;
  require(std::abs(n - std::round(n)) < 1e-9 * n, "step_us", "must divide window_us into whole steps (µs)");
  steps_per_window_ = std::llround(n);
  const std::size_t count = static_cast<std::size_t>(region.width) * region.height;
  states_.resize(count);
  lux_.resize(count);
  samples_.resize(source.transmitter_count());
  for (std::size_t j = 0; j < samples_.size(); ++j) samples_[j] = source.transmitter(j, 0.0, Side::kAfter);
  for (int ry = 0; ry < region.height; ++ry) {
    for (int rx = 0; rx < region.width; ++rx) {
      const int x = region.x0 + rx;
      const int y = region.y0 + ry;
      const auto index = static_cast<std::uint32_t>(y * geometry_.width + x);
      const std::size_t r = static_cast<std::size_t>(ry) * region.width + static_cast<std::size_t>(rx);
      model_.init(states_[r], index, static_cast<double>(background_[index]), 0.0);
      double lux = static_cast<double>(background_[index]);
      for (const TransmitterSample& s : samples_) lux += s.irradiance_at(x, y);
      lux_[r] = lux;
    }
  }
}

void DenseEmulator::generate(TimeUs t_end_us, const EventSink& sink) {
  require(t_end_us >= now_, "t_end_us", "must not be before now() (µs)");
  require(t_end_us % config_.window_us == 0, "t_end_us", "must be a multiple of window_us (µs)");
  while (now_ < t_end_us) {
    const TimeUs w1 = now_ + config_.window_us;
    run_window(now_, w1, sink);
    now_ = w1;
  }
}

void DenseEmulator::run_window(TimeUs w0_us, TimeUs w1_us, const EventSink& sink) {
  RawEventBuffer& out = output_.buffer();
  for (long long n = 0; n < steps_per_window_; ++n) {
    const double t1 = (n + 1 == steps_per_window_) ? static_cast<double>(w1_us)
                                                   : static_cast<double>(w0_us) + step_us_ * static_cast<double>(n + 1);
    for (std::size_t j = 0; j < samples_.size(); ++j) samples_[j] = source_.transmitter(j, t1, Side::kAfter);
    ++frame_;
    for (int ry = 0; ry < region_.height; ++ry) {
      const int y = region_.y0 + ry;
      for (int rx = 0; rx < region_.width; ++rx) {
        const int x = region_.x0 + rx;
        const auto index = static_cast<std::uint32_t>(y * geometry_.width + x);
        const std::size_t r = static_cast<std::size_t>(ry) * region_.width + static_cast<std::size_t>(rx);
        PixelState& s = states_[r];
        double lux = static_cast<double>(background_[index]);
        for (const TransmitterSample& smp : samples_) lux += smp.irradiance_at(x, y);
        const double i0 = lux_[r];
        const double t0 = s.t;
        // v2e-style noise: one Bernoulli trial per pixel and frame.
        const NoiseField::FrameTrial noise =
            noise_.frame_trial(index, i0, t0, t1, PixelModel::kStreamDenseNoise, frame_);
        step_with_trial(model_, s, index, t1, i0, lux, noise, out, stats_.noise_blind);
        lux_[r] = lux;
      }
    }
    stats_.steps += static_cast<std::uint64_t>(states_.size());
  }
  output_.flush(w0_us, w1_us, sink, stats_);
}

}  // namespace evlink::sim::emulator
