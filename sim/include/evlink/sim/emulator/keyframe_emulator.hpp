// Emulator for a moving background (camera ego-motion): key frames for B, exact transmitters.
//
// When the camera moves, the background image B(pixel, t) changes on every pixel, so the sparse
// emulator's closed-form free pixels (constant input) do not apply. Here B is taken from the
// source at key frames t_k (IrradianceSource::background_at) spaced so that the background's
// image moves at most keyframe_max_motion_px between two of them, and is linear in time in
// between — v2e's frame interpolation, with key frames placed by the motion rather than by a
// video's frame rate. The transmitters are handled as in the sparse emulator:
//
//   I_k(t) = B_k(t_a) + (B_k(t_b) − B_k(t_a))·(t − t_a)/(t_b − t_a) + Σ_j m_j(t) F_j(x_k − c_j(t)),
//
// on each key interval [t_a, t_b], cut for the pixels a transmitter touches at every modulation
// breakpoint of the source and wherever a transmitter moves by max_motion_px, with each pixel
// advanced by the exact piecewise solution of PixelModel::step (crossings timed by the pixel's
// own dynamics inside each piece, not at key frames). Every other pixel takes one linear step per
// key interval. Noise: one Bernoulli trial per pixel and key interval with probability r(I)·Δt at
// a uniform instant inside it (as the video emulator; key intervals are ≤ 1 ms, so r·Δt ≪ 1).
//
// Cost: one PixelModel::step per pixel per key interval plus the source's background_at() per
// key frame — O(pixels × key frames), the price of a background that moves everywhere; the
// transmitters stay exact and cheap. Key intervals divide window_us, so output windows are
// complete after their last key interval.
#pragma once

#include <cstdint>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/sim/emulator/config.hpp"
#include "evlink/sim/emulator/emulator.hpp"
#include "evlink/sim/emulator/irradiance_source.hpp"
#include "evlink/sim/emulator/noise_field.hpp"
#include "evlink/sim/emulator/output_stage.hpp"
#include "evlink/sim/emulator/pixel_model.hpp"

namespace evlink::sim::emulator {

class KeyframeEmulator final : public EventEmulator {
 public:
  /// The source must outlive the emulator. Throws ConfigError on an invalid config. Works for a
  /// static source too (then B is the same at every key frame).
  KeyframeEmulator(const EmulatorConfig& config, const IrradianceSource& source);

  void generate(TimeUs t_end_us, const EventSink& sink) override;
  [[nodiscard]] TimeUs now() const noexcept override { return now_; }
  [[nodiscard]] const EmulatorStats& stats() const noexcept override { return stats_; }
  [[nodiscard]] const EmulatorConfig& config() const noexcept override { return config_; }

  /// Key intervals per output window (key spacing = window_us / this).
  [[nodiscard]] int keyframes_per_window() const noexcept { return per_window_; }
  [[nodiscard]] const PixelModel& model() const noexcept { return model_; }
  /// State of pixel (x, y) at now().
  [[nodiscard]] const PixelState& pixel(std::uint16_t x, std::uint16_t y) const;

 private:
  void key_interval(double ta, double tb);

  EmulatorConfig config_;
  const IrradianceSource& source_;
  Geometry geometry_;
  std::size_t tx_count_;
  std::vector<float> bg_a_;  // B at the current key interval's start
  std::vector<float> bg_b_;  // B at its end
  std::vector<double> log_a_;  // ln(B + I_dark) at the start (what step_with_log needs)
  PixelModel model_;
  NoiseField noise_;
  OutputStage output_;
  EmulatorStats stats_{};
  PixelArray<PixelState> states_;
  int per_window_ = 1;
  TimeUs now_ = 0;
  std::uint64_t key_ = 0;  // key intervals done (keys the noise draws)

  // Per key interval, reused: nodes, the transmitter samples at both ends of each node interval,
  // and the pixels some transmitter touches (marked with the key's serial).
  std::vector<double> nodes_;
  std::vector<TransmitterSample> start_;  // [node interval][transmitter]
  std::vector<TransmitterSample> end_;
  std::vector<std::uint64_t> lit_mark_;
  std::vector<std::uint32_t> lit_;
};

}  // namespace evlink::sim::emulator
