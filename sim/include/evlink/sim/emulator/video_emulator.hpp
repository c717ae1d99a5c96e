// Video input (as v2e): a sequence of frames → the event stream of the same pixel model.
//
// Each frame gives the irradiance of every pixel (lux at the sensor) at its timestamp t_k. Between
// two frames the irradiance of a pixel is taken as linear in time, I(t) = I_k + (I_{k+1} − I_k)
// (t − t_k)/(t_{k+1} − t_k) — the same interpolation as v2e, whose frames it can replace — and the
// pixel is advanced with the exact piecewise solution of the sparse emulator (PixelModel::step:
// lin-log photoreceptor, intensity-dependent low-pass, per-pixel thresholds with mismatch,
// refractory reset at its end, latency and jitter), so every crossing is timed inside the frame
// interval by the pixel's own dynamics, not at frame instants and not by uniform sub-steps.
// Noise is drawn as in the dense reference emulator: one Bernoulli trial per pixel and frame
// interval with probability r(I)·Δt (leak, shot and hot-pixel rates of the NoiseField built on the
// first frame; r·Δt is clipped at 1, so frame intervals longer than 1/r under-count noise — use
// fps ≥ 100 for noise statistics), at a uniform time inside the interval.
//
// Frames in DN are mapped to lux by the caller (apps/testbed video_frames: sRGB/gamma decode,
// then × full_scale_lux). Output: one sorted batch per window_us, through the same OutputStage
// (latency, ERC) as the other emulators.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/sim/emulator/config.hpp"
#include "evlink/sim/emulator/noise_field.hpp"
#include "evlink/sim/emulator/output_stage.hpp"
#include "evlink/sim/emulator/pixel_model.hpp"

namespace evlink::sim::emulator {

class VideoEmulator {
 public:
  /// `first` is the irradiance (lux, row-major, width·height values) at time t0_us; the pixels
  /// start settled on it. Throws ConfigError.
  VideoEmulator(const EmulatorConfig& config, Geometry geometry, std::span<const float> first, double t0_us = 0.0);

  /// The next frame at t_us (> the previous frame's time). Emits every window that ends at or
  /// before t_us. Throws ConfigError on a bad frame (size, values, time).
  void add_frame(std::span<const float> lux, double t_us, const EventSink& sink);
  /// Emits the remaining events up to the last frame's time (rounded up to a window).
  void finish(const EventSink& sink);

  [[nodiscard]] const EmulatorStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const PixelModel& model() const noexcept { return model_; }
  [[nodiscard]] double last_frame_us() const noexcept { return t_last_; }
  [[nodiscard]] std::uint64_t frames() const noexcept { return frame_; }

 private:
  void check_frame(std::span<const float> lux) const;
  void flush_until(TimeUs t, const EventSink& sink);

  EmulatorConfig config_;
  Geometry geometry_;
  PixelModel model_;
  NoiseField noise_;
  OutputStage output_;
  EmulatorStats stats_{};
  std::vector<PixelState> states_;
  std::vector<float> lux_;   // previous frame
  double t_last_ = 0.0;
  TimeUs flushed_ = 0;       // output delivered up to here (a multiple of window_us)
  std::uint64_t frame_ = 0;
};

}  // namespace evlink::sim::emulator
