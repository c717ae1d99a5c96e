// Video input: frames → events with the exact pixel model (video_emulator.hpp).
#include "evlink/sim/emulator/video_emulator.hpp"

#include <cmath>

#include "evlink/core/error.hpp"
#include "evlink/sim/emulator/random.hpp"

namespace evlink::sim::emulator {

namespace {

const EmulatorConfig& validated(const EmulatorConfig& c) {
  validate(c);
  return c;
}

Geometry checked(Geometry g) {
  require(g.known(), "geometry", "frame width and height must be > 0 (px)");
  return g;
}

}  // namespace

VideoEmulator::VideoEmulator(const EmulatorConfig& config, Geometry geometry, std::span<const float> first,
                             double t0_us)
    : config_(validated(config)),
      geometry_(checked(geometry)),
      model_(config_, geometry_),
      noise_(config_.pixel, geometry_, first),
      output_(config_.sensor, config_.window_us),
      t_last_(t0_us) {
  check_frame(first);
  require(std::isfinite(t0_us) && t0_us >= 0.0, "t0_us", "first frame time must be finite and >= 0 (µs)");
  states_.resize(first.size());
  lux_.assign(first.begin(), first.end());
  for (std::uint32_t i = 0; i < states_.size(); ++i) model_.init(states_[i], i, static_cast<double>(first[i]), t0_us);
  flushed_ = static_cast<TimeUs>(std::floor(t0_us / static_cast<double>(config_.window_us))) * config_.window_us;
}

void VideoEmulator::check_frame(std::span<const float> lux) const {
  require(lux.size() == static_cast<std::size_t>(geometry_.width) * geometry_.height, "frame",
          "must have width x height values (px)");
  for (const float v : lux) require(std::isfinite(v) && v >= 0.0F, "frame", "irradiance must be finite and >= 0 (lux)");
}

void VideoEmulator::add_frame(std::span<const float> lux, double t_us, const EventSink& sink) {
  check_frame(lux);
  require(std::isfinite(t_us) && t_us > t_last_, "frame time", "must increase from frame to frame (µs)");
  RawEventBuffer& out = output_.buffer();
  const double t0 = t_last_;
  ++frame_;
  for (std::uint32_t index = 0; index < states_.size(); ++index) {
    PixelState& s = states_[index];
    const double i0 = static_cast<double>(lux_[index]);
    const double i1 = static_cast<double>(lux[index]);
    const NoiseField::FrameTrial noise = noise_.frame_trial(index, i0, t0, t_us, PixelModel::kStreamDenseNoise, frame_);
    step_with_trial(model_, s, index, t_us, i0, i1, noise, out, stats_.noise_blind);
    lux_[index] = lux[index];
  }
  stats_.steps += states_.size();
  t_last_ = t_us;
  // A window that ends by this frame is complete: later frames only produce crossings after t_us,
  // and latency only delays stamps (events stamped past a window wait in the output stage).
  flush_until(static_cast<TimeUs>(std::floor(t_us)), sink);
}

void VideoEmulator::flush_until(TimeUs t, const EventSink& sink) {
  while (flushed_ + config_.window_us <= t) {
    output_.flush(flushed_, flushed_ + config_.window_us, sink, stats_);
    flushed_ += config_.window_us;
  }
}

void VideoEmulator::finish(const EventSink& sink) {
  const auto end = static_cast<TimeUs>(std::ceil(t_last_ / static_cast<double>(config_.window_us))) * config_.window_us;
  flush_until(end, sink);
}

}  // namespace evlink::sim::emulator
