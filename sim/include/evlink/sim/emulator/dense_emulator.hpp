// Dense reference emulator: v2e-style frame stepping over a region, same pixel model.
//
// Every step_us the irradiance of every pixel of the region is sampled (like a video frame at
// 1/step_us fps); between two frames it is taken as linear in time and each pixel is advanced with
// the same exact piecewise solution as the sparse emulator (PixelModel::step), so crossings are
// interpolated inside the frame interval with the pixel's own dynamics (not v2e's uniform
// sub-steps). Noise is drawn v2e-style: one Bernoulli trial per pixel and frame with probability
// r_k(I)·step (hashed from seed, pixel and frame, so the draw order does not matter), at a uniform
// time inside the frame. Modulation edges between frames are smeared over one frame interval,
// so this mode agrees with the sparse one to within one step.
//
// It is the correctness oracle of the sparse emulator in tests and the baseline in
// bench/emulator_bench.cpp. Cost: O(region pixels × steps).
#pragma once

#include <cstdint>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/sim/emulator/config.hpp"
#include "evlink/sim/emulator/irradiance_source.hpp"
#include "evlink/sim/emulator/noise_field.hpp"
#include "evlink/sim/emulator/output_stage.hpp"
#include "evlink/sim/emulator/pixel_model.hpp"

namespace evlink::sim::emulator {

/// Rectangle of pixels [x0, x0 + width) × [y0, y0 + height).
struct Region {
  std::uint16_t x0 = 0;
  std::uint16_t y0 = 0;
  std::uint16_t width = 0;
  std::uint16_t height = 0;
};

class DenseEmulator {
 public:
  /// step_us must divide window_us into a whole number of steps. The region must lie inside the
  /// source's array; events carry array coordinates.
  DenseEmulator(const EmulatorConfig& config, const IrradianceSource& source, Region region, double step_us);

  /// Simulates up to t_end_us (a multiple of window_us, ≥ now()), one sink call per window.
  void generate(TimeUs t_end_us, const EventSink& sink);

  [[nodiscard]] TimeUs now() const noexcept { return now_; }
  [[nodiscard]] const EmulatorStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const PixelModel& model() const noexcept { return model_; }
  [[nodiscard]] const NoiseField& noise() const noexcept { return noise_; }

 private:
  void run_window(TimeUs w0, TimeUs w1, const EventSink& sink);

  EmulatorConfig config_;
  const IrradianceSource& source_;
  Geometry geometry_;
  Region region_;
  double step_us_;
  long long steps_per_window_;
  std::vector<float> background_;
  PixelModel model_;
  NoiseField noise_;
  OutputStage output_;
  EmulatorStats stats_{};
  std::vector<PixelState> states_;    // region pixels, row-major
  std::vector<double> lux_;           // irradiance of each region pixel at the last frame
  std::vector<TransmitterSample> samples_;
  TimeUs now_ = 0;
  std::uint64_t frame_ = 0;
};

}  // namespace evlink::sim::emulator
